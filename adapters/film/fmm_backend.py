"""FILM's Fast Marching planner, with scikit-fmm, on FILM's 240 x 240, 5 cm maps.

- obstacles dilated by square(4), then disk(1); cells the agent visited and its own 3 x 3 stay free,
  cells where a MoveAhead failed become obstacles;
- the FMM distance to the goal cells; when the agent cannot reach them ("planner broken") the goal
  is grown until it can;
- the short-term goal is the best of 9 candidates: the agent's cell and the 8 cells 5 cells away;
- a diagonal short-term goal exactly on the 45 degree line, with a known obstacle straight ahead, is
  turned to rather than walked at (a tie FILM's rule breaks towards "ahead");
- stop when the distance is under 11 cells (once the goal is found), after turning to face it;
- exploration while the goal is unseen: FILM's random goal, redrawn every 25 steps, or the nearest
  frontier (``exploration: frontier``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import skfmm
from pydantic import Field
from skimage.morphology import dilation, disk, footprint_rectangle

from adapters.film.conventions import (MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT, face_then_stop, relative_angle,
                                       turn_or_go)
from film_pip.config import TypedConfig

_DIRECTIONS = [(0, 0)] + [(round(np.sin(a)), round(np.cos(a))) for a in np.radians(np.arange(0, 360, 45))]


class FILMFMMConfig(TypedConfig):
    type: Literal["film_fmm"] = "film_fmm"
    exploration: Literal["random", "frontier"] = "random"
    random_goal_every: int = Field(25, ge=1)
    step_size: int = Field(5, ge=1, description="cells to a short-term goal")
    stop_distance: float = Field(11.0, gt=0, description="stop under this FMM distance (cells)")
    frontier_min_cells: float = Field(20.0, ge=0, description="frontier exploration: nearest frontier considered (cells)")
    seed: int = 0


def fmm_distance(traversible: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Distance to the goal cells over traversible cells (goal cells count as reachable); inf elsewhere."""
    phi = np.where(goal, -1.0, 1.0)
    mask = ~(traversible | goal)
    if not goal.any():
        return np.full(goal.shape, np.inf)
    try:
        dist = skfmm.distance(np.ma.MaskedArray(phi, mask), dx=1.0)
    except ValueError:
        return np.where(goal, 0.0, np.inf)
    out = np.ma.filled(dist.astype(float), np.inf)
    out[goal] = 0.0
    return out


class FILMFMM:
    """Registered as the ``film_fmm`` planner; it acts on FILM's inputs (see adapters.film.FILMPlanner)."""

    acts_on_film_inputs = True
    config_class = FILMFMMConfig

    def __init__(self, config: FILMFMMConfig | None = None, **_: object):
        self.config = config or FILMFMMConfig()
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.config.seed)
        self.collision: np.ndarray | None = None
        self.visited: np.ndarray | None = None
        self.explore_goal: tuple[int, int] | None = None
        self.steps = 0
        self.last: tuple[tuple[int, int], float, int] | None = None  # cell, heading, action
        self.col_width = 1

    # -- maps --------------------------------------------------------------------------------
    def _note_move(self, cell: tuple[int, int], heading: float, shape: tuple[int, int]) -> None:
        if self.collision is None or self.collision.shape != shape:
            self.collision = np.zeros(shape, bool)
            self.visited = np.zeros(shape, bool)
        if self.last is not None and self.last[2] == MOVE_AHEAD and self.last[0] == cell:
            # the move failed: block a strip just ahead, widening with each repeated collision,
            # as FILM's collision map does
            self.col_width = min(self.col_width + 2, 11)
            o = np.radians(heading)
            ahead, side = np.array([np.sin(o), np.cos(o)]), np.array([np.cos(o), -np.sin(o)])
            for k in range(2, self.config.step_size + 1):
                for j in range(-(self.col_width // 2), self.col_width // 2 + 1):
                    r, c = np.rint(np.array(cell) + k * ahead + j * side).astype(int)
                    if 0 <= r < shape[0] and 0 <= c < shape[1]:
                        self.collision[r, c] = True
        elif self.last is not None and self.last[0] != cell:
            self.col_width = 1
        self.visited[max(0, cell[0] - 1): cell[0] + 2, max(0, cell[1] - 1): cell[1] + 2] = True

    def traversible(self, map_pred: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
        obstacles = np.rint(map_pred) > 0
        obstacles = dilation(dilation(obstacles, footprint_rectangle((4, 4))), disk(1))
        trav = ~obstacles
        trav[self.collision] = False
        trav[self.visited] = True
        trav[max(0, cell[0] - 1): cell[0] + 2, max(0, cell[1] - 1): cell[1] + 2] = True
        return trav

    def _exploration_goal(self, trav: np.ndarray, exp: np.ndarray, cell, reach: np.ndarray) -> np.ndarray:
        goal = np.zeros(trav.shape, bool)
        if self.config.exploration == "frontier":
            known = exp > 0.5
            # only frontiers the map can lead to: one walled off by what is already mapped was the
            # nearest again after every failed move, and the agent pushed into the wall until max_steps
            frontier = trav & known & reach & dilation(~known, footprint_rectangle((3, 3)))
            # the edges of the view cone start beside the agent: only frontiers a metre away or more
            # lead somewhere new, and the agent keeps its frontier until it is explored (a new
            # nearest one every step makes it dither on the spot)
            rows, cols = np.ogrid[: trav.shape[0], : trav.shape[1]]
            away = np.hypot(rows - cell[0], cols - cell[1])
            frontier &= away >= self.config.frontier_min_cells
            if frontier.any():
                kept = self.explore_goal
                if kept is None or not frontier[kept]:
                    fr, fc = np.nonzero(frontier)
                    k = int(np.argmin(away[fr, fc]))
                    self.explore_goal = (int(fr[k]), int(fc[k]))
                goal[self.explore_goal] = True
                return goal
        if self.explore_goal is None or self.steps % self.config.random_goal_every == 0 \
                or np.hypot(cell[0] - self.explore_goal[0], cell[1] - self.explore_goal[1]) < self.config.stop_distance:
            self.explore_goal = (int(self.rng.integers(0, trav.shape[0])), int(self.rng.integers(0, trav.shape[1])))
        goal[self.explore_goal] = True
        return goal

    # -- one decision ----------------------------------------------------------------------
    def act(self, inputs: dict, cell: tuple[int, int], heading: float) -> tuple[int, dict]:
        map_pred = np.asarray(inputs["map_pred"], dtype=np.float32)
        self._note_move(cell, heading, map_pred.shape)
        trav = self.traversible(map_pred, cell)
        found = bool(inputs.get("found_goal"))
        goal = np.asarray(inputs["goal"]) > 0.5 if found else np.zeros(trav.shape, bool)
        here = np.zeros(trav.shape, bool)
        here[cell] = True
        reach = np.isfinite(fmm_distance(trav, here))
        if not goal.any():
            found = False
            exp = np.asarray(inputs.get("exp_pred", np.ones_like(map_pred)))
            goal = self._exploration_goal(trav, exp, cell, reach)
        grown = 0
        while not (goal & reach).any() and grown < 40:  # planner broken: grow the goal until reachable
            goal = dilation(goal, disk(2))
            grown += 1
        dist = fmm_distance(trav, goal)
        info = {"found_goal": found, "distance": float(dist[cell]), "grown": grown}
        if found and dist[cell] < self.config.stop_distance:
            return self._done(cell, heading, face_then_stop(goal, cell, heading), info)
        stg = self.short_term_goal(dist, cell, trav)
        if stg == cell:
            if found:  # a local minimum: as close as the map allows
                return self._done(cell, heading, face_then_stop(goal, cell, heading), info)
            self.explore_goal = None  # nowhere better to go: redraw the exploration goal
        info["stg"] = stg
        action = turn_or_go(heading, cell, stg)
        rel = relative_angle(heading, cell, stg)
        if action == MOVE_AHEAD and rel != 0.0 and not self._ahead_traversible(trav, cell, heading):
            # a diagonal short-term goal sits exactly on FILM's 45 degree line, where the rule says
            # "ahead"; with 90 degree turns and 25 cm moves, ahead is then a known obstacle, so turn
            action = ROTATE_RIGHT if rel > 0 else ROTATE_LEFT
        return self._done(cell, heading, action, info)

    def _ahead_traversible(self, trav: np.ndarray, cell: tuple[int, int], heading: float) -> bool:
        o = np.radians(heading)
        for k in range(1, self.config.step_size + 1):
            r, c = int(round(cell[0] + k * np.sin(o))), int(round(cell[1] + k * np.cos(o)))
            if not (0 <= r < trav.shape[0] and 0 <= c < trav.shape[1]) or not trav[r, c]:
                return False
        return True

    def short_term_goal(self, dist: np.ndarray, cell: tuple[int, int], trav: np.ndarray) -> tuple[int, int]:
        """The best of FILM's 9 candidates. A grown goal covers obstacle cells at distance 0; those are
        no place to step to, so only traversible candidates count."""
        best, best_d = cell, dist[cell]
        s = self.config.step_size
        for dr, dc in _DIRECTIONS[1:]:
            r, c = cell[0] + dr * s, cell[1] + dc * s
            if 0 <= r < dist.shape[0] and 0 <= c < dist.shape[1] and trav[r, c] and dist[r, c] < best_d:
                best, best_d = (r, c), dist[r, c]
        return best

    def _done(self, cell, heading, action: int, info: dict) -> tuple[int, dict]:
        self.last = (cell, heading, action)
        self.steps += 1
        return action, info
