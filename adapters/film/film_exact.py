"""FILM's own planner, action for action: ``Sem_Exp_Env_Agent_Thor._plan``, ``_get_stg`` and ``FMMPlanner``.

Re-implemented from FILM's public code (soyeonm/FILM: ``agents/sem_exp_thor.py``, ``envs/utils/fmm_planner.py``,
``utils/control_helper.py``), with its ALFRED settings: ``obstacle_selem`` 4, ``stop_cond`` 0.55,
``step_size`` 5, ``collision_threshold`` 0.20, no semantic policy. ``tests/test_film_exact.py`` replays
scenarios recorded from FILM's code and requires every action to match.

One decision, as FILM takes it:
- traversible: the map dilated by square(4), collision cells blocked, visited cells and the agent's 3 x 3
  free, a border of one traversible cell, then the obstacles grown by disk(1);
- the goal: the centre of each 8-connected goal region (the object itself is added back once seen);
- Fast Marching from the goal with scikit-fmm, on the zero level set of the goal cells;
- "planner broken" (the agent's cell is at the largest distance): with the goal seen, the goal grows by a
  cross dilation until reachable (60 at most), else a random reachable cell becomes a "wall goal";
- the short-term goal: the best of the agent's cell, the 4 cells 5 away and the 4 diagonal ones, skipping
  any whose distance falls by more than 1.5 x its length;
- stop under 11 cells (7 once the goal was grown 6 times or more); a stop that is not at the real goal
  looks down, up and left (action 5, four times at most), then turns left;
- the turn rule: more than 45 degrees off, turn; else MoveAhead.

The improved FILM-style planner is ``film_fmm`` (``adapters/film/fmm_backend.py``); the differences are
listed there and in docs/architecture.md.
"""

from __future__ import annotations

import copy
from typing import Literal

import numpy as np
import skfmm
from numpy import ma
from pydantic import Field
from scipy import ndimage
from skimage.morphology import disk, label

from adapters.film.conventions import LOOK_DOWN_UP_LEFT, MOVE_AHEAD, ROTATE_LEFT, STOP, turn_or_go
from film_pip.config import TypedConfig


class FILMExactConfig(TypedConfig):
    type: Literal["film_exact"] = "film_exact"
    map_resolution_cm: int = Field(5, description="FILM's args.map_resolution")
    obstacle_selem: int = Field(4, ge=1, description="FILM's args.obstacle_selem (ALFRED: 4)")
    stop_cond: float = Field(0.55, description="FILM's args.stop_cond, in metres")
    step_size: int = Field(5, ge=1, description="FILM's args.step_size, cells to a short-term goal")
    collision_threshold: float = Field(0.20, description="FILM's args.collision_threshold, metres")
    max_look_arounds: int = Field(4, ge=0, description="action 5 before a left turn, at a stop short of the goal")
    num_local_steps: int = Field(25, ge=1, description="FILM's args.num_local_steps: its main loop sets "
                                 "newly_goal_set every that many steps")
    process_index: int = Field(0, ge=0, description="FILM's scene index e, which seeds its exploration goal")
    prior_steps: int = Field(
        0, ge=0, description="FILM's self.steps before the first call after reset(). FILM counts it over a whole "
        "ALFRED episode and skips its 'planner broken' recovery at step 1 only; 0 plans as at an episode's "
        "first step, 1 as at any later subgoal")


def binary_dilation(image: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """``skimage.morphology.binary_dilation`` as FILM called it (deprecated in scikit-image 0.26): an even
    footprint is padded at its end to odd size, then scipy dilates (which mirrors it)."""
    fp = np.asarray(footprint, bool)
    fp = np.pad(fp, [(0, 1 - n % 2) for n in fp.shape])
    return ndimage.binary_dilation(np.asarray(image) != 0, structure=fp, border_value=False)


def _with_border(mat: np.ndarray, value: float) -> np.ndarray:
    out = np.full((mat.shape[0] + 2, mat.shape[1] + 2), float(value))
    out[1:-1, 1:-1] = mat
    return out


def _candidate_mask(size: int) -> np.ndarray:
    """The agent's cell, the 4 cells ``step`` away and the 4 diagonal ones, in a size x size window."""
    mask = np.zeros((size, size))
    mid = size // 2
    for r, c in ((0, mid), (-1, mid), (mid, 0), (mid, -1), (0, 0), (-1, -1), (0, -1), (-1, 0), (mid, mid)):
        mask[r, c] = 1
    return mask


def _candidate_lengths(size: int, dr: float, dc: float) -> np.ndarray:
    """Each window cell's distance from the agent (at least 5), for the ratio test."""
    i, j = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    mid = size // 2
    return np.maximum(5, np.hypot((i + 0.5) - (mid + dr), (j + 0.5) - (mid + dc)))


def fmm_to_goal(traversible: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """FILM's ``set_multi_goal``: distance from the goal cells over the traversible ones; the cells it cannot
    reach get the largest distance plus one."""
    phi = ma.masked_values(traversible * 1, 0)
    phi[goal == 1] = 0
    dist = skfmm.distance(phi, dx=1)
    return ma.filled(dist, np.max(dist) + 1)


def short_term_goal(dist: np.ndarray, state: tuple[int, int], step: int, stop_cells: float
                    ) -> tuple[tuple[int, int], bool]:
    """FILM's ``get_short_term_goal`` on the bordered map: (short-term goal cell, stop)."""
    size = 2 * step + 1
    far = dist.shape[0] ** 2
    padded = np.pad(dist, step, "constant", constant_values=far)
    window = padded[state[0]: state[0] + size, state[1]: state[1] + size].copy()
    mask = _candidate_mask(size)
    window = window * mask + (1 - mask) * far
    stop = window[step, step] < stop_cells
    window -= window[step, step]
    window[window / _candidate_lengths(size, 0.0, 0.0) < -1.5] = 1
    r, c = np.unravel_index(np.argmin(window), window.shape)
    return (int(r) + state[0] - step, int(c) + state[1] - step), bool(stop)


def goal_centres(goal: np.ndarray) -> np.ndarray:
    """One cell per 8-connected goal region: its rounded mean."""
    regions = label(goal, connectivity=2)
    out = np.zeros(goal.shape)
    for k in range(1, int(regions.max()) + 1):
        rows, cols = np.where(regions == k)
        out[int(np.rint(rows.mean())), int(np.rint(cols.mean()))] = 1
    return out


def cross_dilation(goal: np.ndarray, magnitude: int, thickness: int = 3) -> np.ndarray:
    """FILM's ``_add_cross_dilation``, in place: around every goal cell, a cross of arm ``magnitude`` whose
    bars are ``2 * thickness - 1`` cells thick (FILM draws them line by line; this is the same set as one
    dilation), kept inside the map."""
    arm, half = magnitude, thickness - 1
    seed = (goal != 0).astype(np.uint8)
    # the cross is two bars, and each bar's dilation is separable: two 1-D maximum filters
    tall = ndimage.maximum_filter(seed, size=(2 * arm + 1, 2 * half + 1), mode="constant")
    wide = ndimage.maximum_filter(seed, size=(2 * half + 1, 2 * arm + 1), mode="constant")
    goal[(tall | wide) != 0] = 1
    return goal


def connected_to_agent(start: list[int], traversible: np.ndarray, seed: int, visited: np.ndarray) -> tuple:
    """FILM's ``_where_connected_to_curr_pose``: the cells of the region the agent stands in."""
    non_traversible = 1 - traversible * 1
    stood = np.where(visited == 1)
    count = 0
    while traversible[start[0] + 1, start[1] + 1] == 0 and count < 100:
        np.random.seed(seed + count)  # FILM draws from numpy's global generator, seeded by its step
        k = np.random.choice(len(stood[0]))
        start = [stood[0][k], stood[1][k]]
        count += 1
    regions = label(traversible, connectivity=2)

    def region_of(cell):
        where = np.where(regions == regions[cell[0] + 1, cell[1] + 1])
        wrong = len(where[0]) < len(stood[0]) or np.sum(traversible[where]) < np.sum(non_traversible[where])
        return where, wrong

    where, wrong = region_of(start)
    count = 0
    while wrong and count < min(len(stood[0]), 100):
        where, wrong = region_of((stood[0][count], stood[1][count]))
        count += 1
    return where


class FILMExact:
    """Registered as the ``film_exact`` planner; it acts on FILM's inputs (see adapters.film.FILMPlanner).

    ``planner_inputs`` may carry FILM's ``goal_spotted`` and ``newly_goal_set``.
    Without them it does what FILM's main loop (``main.py``, no semantic policy) does: ``goal_spotted`` is
    ``found_goal``, ``newly_goal_set`` is true every ``num_local_steps`` calls, and while the goal object is
    not on the map the goal is FILM's one exploration cell, drawn once from numpy seeded by the process
    index."""

    acts_on_film_inputs = True
    config_class = FILMExactConfig

    def __init__(self, config: FILMExactConfig | None = None, **_: object):
        self.config = config or FILMExactConfig()
        self.reset()

    def reset(self) -> None:
        self.collision_map: np.ndarray | None = None
        self.visited: np.ndarray | None = None
        self.col_width = 5
        self.curr_loc: list[float] | None = None
        self.last_action: int | None = None
        self.look_arounds = 0
        self.prev_wall_goal: np.ndarray | None = None
        self.dilation_deg = 0
        self.steps = self.config.prior_steps  # FILM's self.steps: calls so far, this one included
        self.steps_taken = 0  # actions taken before this call (seeds FILM's random goals)

    # -- FILM's _plan ------------------------------------------------------------------------
    def act(self, inputs: dict, cell: tuple[int, int] | None = None, heading: float | None = None
            ) -> tuple[int, dict]:
        cfg = self.config
        self.steps += 1
        calls = self.steps - cfg.prior_steps  # this subgoal's calls, this one included
        newly_goal_set = bool(inputs.get("newly_goal_set", (calls - 1) % cfg.num_local_steps == 0))
        if newly_goal_set:
            self.look_arounds = 0
        map_pred = np.rint(np.asarray(inputs["map_pred"], dtype=float))
        if self.collision_map is None or self.collision_map.shape != map_pred.shape:
            self.collision_map = np.zeros(map_pred.shape)
            self.visited = np.zeros(map_pred.shape)
        x, y, o, gx1, gx2, gy1, gy2 = (float(v) for v in np.asarray(inputs["pose_pred"]).ravel()[:7])
        gx1, gx2, gy1, gy2 = int(gx1), int(gx2), int(gy1), int(gy2)
        last_loc, self.curr_loc = self.curr_loc, [x, y, o]
        start = [int(y * 100.0 / cfg.map_resolution_cm - gx1), int(x * 100.0 / cfg.map_resolution_cm - gy1)]
        start = [min(max(0, start[0]), map_pred.shape[0] - 1), min(max(0, start[1]), map_pred.shape[1] - 1)]
        self.visited[gx1:gx2, gy1:gy2][start[0], start[1]] = 1
        if self.last_action == MOVE_AHEAD and last_loc is not None:
            self._note_collision(last_loc, self.curr_loc)
        found_goal = bool(inputs.get("found_goal"))
        goal_spotted = bool(inputs.get("goal_spotted", found_goal))
        goal = np.array(inputs["goal"], dtype=float)
        if not found_goal and not goal.any():
            goal = self._exploration_goal(goal.shape)
        stg, stop, real_goal = self._short_term_goal(map_pred, start, goal, (gx1, gx2, gy1, gy2), found_goal,
                                                     goal_spotted, newly_goal_set)
        if stop and real_goal:
            action = STOP
        elif stop:
            if self.look_arounds < cfg.max_look_arounds:
                action = LOOK_DOWN_UP_LEFT
                self.look_arounds += 1
            else:
                action = ROTATE_LEFT
        else:
            action = turn_or_go(o % 360.0, (start[0], start[1]), stg)
        self.last_action = action
        self.steps_taken += 1
        return action, {"stg": stg, "stop": stop, "real_goal": real_goal, "dilation": self.dilation_deg}

    def _exploration_goal(self, shape: tuple[int, int]) -> np.ndarray:
        e = self.config.process_index
        np.random.seed(e)
        r = np.random.choice(shape[0])
        np.random.seed(e + 1000)
        c = np.random.choice(shape[1])
        goal = np.zeros(shape)
        goal[r, c] = 1
        return goal

    def _note_collision(self, last: list[float], now: list[float]) -> None:
        """A MoveAhead that left the agent within ``collision_threshold``: block a strip ahead of where it
        stood, widening by 5 cells (to 15) while it does not move at all."""
        x1, y1, t1 = last
        x2, y2, _ = now
        if abs(x1 - x2) < 0.05 and abs(y1 - y2) < 0.05:
            self.col_width = min(self.col_width + 5, 15)
        else:
            self.col_width = 5
        if np.hypot(x1 - x2, y1 - y2) >= self.config.collision_threshold:
            return
        res = self.config.map_resolution_cm
        width, t = self.col_width, np.deg2rad(t1)
        for i in range(2):
            for j in range(width):
                wx = x1 + 0.05 * ((i + 4) * np.cos(t) + (j - width // 2) * np.sin(t))
                wy = y1 + 0.05 * ((i + 4) * np.sin(t) - (j - width // 2) * np.cos(t))
                r, c = int(round(wy * 100 / res)), int(round(wx * 100 / res))
                r = min(max(0, r), self.collision_map.shape[0] - 1)
                c = min(max(0, c), self.collision_map.shape[1] - 1)
                self.collision_map[r, c] = 1

    # -- FILM's _get_stg ---------------------------------------------------------------------
    def _traversible(self, grid: np.ndarray, start: list[int], window: tuple[int, int, int, int]) -> np.ndarray:
        gx1, gx2, gy1, gy2 = window
        selem = np.ones((self.config.obstacle_selem, self.config.obstacle_selem), bool)
        trav = binary_dilation(grid, selem) != True  # noqa: E712 - FILM's expression, on a bool array
        trav[self.collision_map[gx1:gx2, gy1:gy2] == 1] = 0
        trav[self.visited[gx1:gx2, gy1:gy2] == 1] = 1
        # FILM's slice, negative bounds and all
        trav[int(start[0]) - 1:int(start[0]) + 2, int(start[1]) - 1:int(start[1]) + 2] = 1
        blocked = 1 - _with_border(trav, 1)
        return (binary_dilation(blocked, disk(1)) != True) * 1.0  # noqa: E712

    def _short_term_goal(self, grid, start, goal, window, found_goal: bool, goal_spotted: bool,
                         newly_goal_set: bool):
        cfg = self.config
        if goal.shape == grid.shape:
            goal = _with_border(goal, 0)
        original_goal = copy.deepcopy(goal)
        traversible = self._traversible(grid, start, window)
        if newly_goal_set:
            self.prev_wall_goal, self.dilation_deg = None, 0
        if len(np.where(goal != 0)[0]) > 1:
            goal = goal_centres(goal)
        goal_copy = copy.deepcopy(goal)
        if self.prev_wall_goal is not None and not goal_spotted:
            goal = self.prev_wall_goal
        if self.dilation_deg != 0:
            goal = cross_dilation(goal, self.dilation_deg)
        if goal_spotted:
            goal[np.where(original_goal == 1)] = 1
        dist = self._fmm(traversible, goal)

        def broken(d):
            return d[start[0] + 1, start[1] + 1] == d.max()

        wall_goal = False
        if broken(dist) and self.steps > 1:
            if goal_spotted:  # the goal in an obstruction: grow it until it can be reached
                while broken(dist) and self.dilation_deg < 60:
                    goal = cross_dilation(copy.deepcopy(goal_copy), self.dilation_deg + 1)
                    self.dilation_deg += 1
                    goal[np.where(original_goal == 1)] = 1
                    if np.sum(goal) == 0:
                        goal = goal_copy
                    dist = self._fmm(traversible, goal)
                if self.dilation_deg == 60:
                    self.dilation_deg = 0
                    goal, dist = self._wall_goal(traversible, start, goal.shape)
                    wall_goal = True
            else:  # a goal in a wall, or not yet seen: a random cell of the agent's region
                goal, dist = self._wall_goal(traversible, start, goal.shape)
                wall_goal = True
        stop_cells = max((cfg.stop_cond - (0.2 if self.dilation_deg >= 6 else 0.0)) * 100 / 5.0, 0.2)
        (r, c), stop = short_term_goal(dist, (start[0] + 1, start[1] + 1), cfg.step_size, stop_cells)
        return (r - 1, c - 1), stop, found_goal and not wall_goal

    def _wall_goal(self, traversible, start, shape):
        where = connected_to_agent(start, traversible, self.steps_taken, self.visited)
        np.random.seed(self.steps_taken)
        k = np.random.choice(len(where[0]))
        goal = np.zeros(shape)
        goal[where[0][k], where[1][k]] = 1
        self.prev_wall_goal = goal
        return goal, self._fmm(traversible, goal)

    def _fmm(self, traversible: np.ndarray, goal: np.ndarray) -> np.ndarray:
        try:
            return fmm_to_goal(traversible, goal)
        except ValueError:  # FILM: "just set a random place as goal"
            np.random.seed(self.steps_taken)
            r = np.random.choice(240)
            np.random.seed(self.steps_taken + 1000)
            c = np.random.choice(240)
            goal[r, c] = 1
            return fmm_to_goal(traversible, goal)
