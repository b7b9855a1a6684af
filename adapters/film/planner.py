"""The drop-in for FILM's ``Sem_Exp_Env_Agent_Thor._plan``: ``plan(planner_inputs) -> action id``.

A FILM user replaces the body of ``_plan`` with one call (see the README)::

    self.film_planner = FILMPlanner.from_config({"type": "pip", "checkpoint": "builtin:alfred-nav"})
    self.film_planner.reset({"instruction": high_desc, "categories": self.total_cat2idx_names})
    action = self.film_planner.plan(planner_inputs)   # 0 stop, 1 MoveAhead_25, 2 RotateLeft_90, 3 RotateRight_90

The backend is any registered planner:
- ``film_exact`` (FILM's own planner, action for action) and ``film_fmm`` (FILM-style, improved) act on
  the 240 x 240 maps themselves, as FILM does (a backend with ``acts_on_film_inputs``);
- a grid planner (``pip``, ``fmm``, ``oracle``) plans on the 48 x 48, 25 cm canvas: FILM's maps are
  pooled x5, the semantic channels become cells labelled with their category names, and the next
  waypoint of the plan is turned into FILM's action by FILM's own turn rule. It replans when the
  route runs out, when the next cell turns out blocked, or when the goal is first seen; psi's
  routes never enter a known obstacle. Where a plan ends (``adapters/film/arrival.py``; with
  ``ArrivalConfig.direct_when_found``, right where it starts once the goal object is on the map): with the
  goal object seen, psi walks the last leg to the pose that reaches the instances the plan's goal
  channel went for (between two, one that reaches both), faces the way it says and stops; with it
  unseen, the agent looks towards what it has not seen yet, asks for a new plan, and walks to the
  nearest frontier when that plan stays put (``adapters/film/search.py``, ``SearchConfig``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from pydantic import BaseModel

from adapters.film.conventions import (MOVE_AHEAD, ROTATE_LEFT, STOP, face_heading, face_then_stop, humanize,
                                       pose_to_cell, turn_or_go)
from adapters.film.film_exact import FILMExact
from adapters.film.fmm_backend import FILMFMM
from adapters.film.geometry import FILM_CELLS
from adapters.film.arrival import ArrivalConfig, Instance, stand_for, weighted_instances
from adapters.film.instance_grounding import named_instances
from adapters.film.instance_ranker import goal_instances, load_ranker, put_first
from adapters.film.search import SearchConfig, best_look, frontier_leg, load_prior
from film_pip.grid import in_grid
from film_pip.planners.base import Planner, build_planner
from film_pip.types import Plan, PlanRequest
from mapping.canvas import CanvasLayers, label_canvas, pool_max



def instruction_of(episode_info: dict) -> str:
    """What a language-conditioned backend reads: the subgoal's instruction, the next step's where the
    world hands it over, the task as context."""
    parts = [str(episode_info.get(k, "")).strip() for k in ("instruction", "next_instruction", "task_desc")]
    return " ".join(p for p in parts if p)


def canvas_request(inputs: dict, categories: list[str], instruction: str,
                   visited: np.ndarray | None = None, instruction_heading: float | None = None,
                   blocked: np.ndarray | None = None) -> PlanRequest:
    """FILM's planner_inputs as a 48 x 48 PlanRequest (labels, passable, agent, observed): the map's
    ``canvas`` layers where the world hands them over, else FILM's 5 cm maps pooled. ``blocked`` cells
    (where a move failed) are obstacles whatever the map says."""
    (row, col), heading = pose_to_cell(inputs["pose_pred"])
    layers = inputs.get("canvas")
    if layers is None:
        layers = CanvasLayers.pooled(inputs["map_pred"], inputs.get("exp_pred", np.ones_like(inputs["map_pred"])),
                                     inputs.get("sem_map_pred") if len(categories) else None, FILM_CELLS)
    obstacle = layers.obstacle.copy()
    if blocked is not None:
        obstacle |= blocked
    if visited is not None:
        obstacle &= ~visited  # a cell the agent stood on is free, whatever the map says
    agent = (row // FILM_CELLS, col // FILM_CELLS)
    labels, names = label_canvas(CanvasLayers(obstacle, layers.explored, layers.semantic),
                                 [humanize(c) for c in categories], agent)
    passable = ~obstacle
    passable[agent] = True
    return PlanRequest(labels=labels, label_names=names, passable=passable, agent=agent, instruction=instruction,
                       observed=layers.explored, heading=int(round(heading)) % 360,
                       instruction_heading=None if instruction_heading is None else int(round(instruction_heading)) % 360)


def _goal_seen(inputs: dict) -> np.ndarray | None:
    """FILM's goal map as a mask, when the goal object has been found and is on it; else None."""
    goal = np.asarray(inputs.get("goal", np.zeros(1))) > 0.5
    return goal if inputs.get("found_goal") and goal.any() else None


def _turn_to_look(request: PlanRequest, heading: float, min_gain: int) -> int | None:
    """FILM's turn towards the heading whose view would show the most unknown cells (at least
    ``min_gain``; ``search.best_look``), or None when no heading would."""
    target = best_look(request.observed, request.passable, request.agent, heading, min_gain)
    return None if target is None else face_heading(heading, target)


@dataclass
class EpisodeContext:
    """What the slot was told at the episode's start, and the heading the instruction was given in."""

    instruction: str = ""
    step: str = ""  # the step's own description, and the next step's (the instance ranker reads them apart)
    next_step: str = ""
    categories: list[str] = field(default_factory=list)
    goal_type: str | None = None
    instruction_heading: float | None = None  # the heading at the episode's first step
    start_cell: tuple[int, int] | None = None  # the canvas cell the episode began on

    @property
    def step_text(self) -> str:
        """The step's words and the next step's, without the task: what instances are told by."""
        return " ".join((self.step, self.next_step)).strip()


@dataclass
class RouteState:
    """The route being walked: canvas cells still ahead, where it was meant to end, and its plan."""

    cells: list[tuple[int, int]] = field(default_factory=list)
    end: tuple[int, int] | None = None
    plan: Plan | None = None

    def follow(self, plan: Plan) -> None:
        self.plan, self.cells, self.end = plan, list(plan.waypoints[1:]), plan.goal_cell

    def walk(self, leg: list[tuple[int, int]], end: tuple[int, int] | None = None) -> None:
        """A leg of the slot's own (the last leg, a frontier) instead of the plan's route."""
        self.cells, self.end = list(leg), (leg[-1] if leg else end)


@dataclass
class ContactMap:
    """Canvas cells stood on, and those a MoveAhead failed into (FILM's collision map)."""

    visited: np.ndarray | None = None
    blocked: np.ndarray | None = None
    last_move: tuple[tuple[int, int], int] | None = None  # (FILM cell, action) of the last step


@dataclass
class SearchState:
    """The search for a goal object not yet seen (``adapters/film/search.py``)."""

    found_before: bool = False
    look_turns: int = 0  # quarter turns looking for the goal object where the plan ended
    look_arounds: int = 0


@dataclass
class ArrivalState:
    """The walk to a goal object in sight (``adapters/film/arrival.py``)."""

    last_legs: int = 0
    stop_looks: int = 0  # quarter turns looking around before a stop (ArrivalConfig.look_before_stop)
    looked_since_plan: bool = False


class FILMPlanner:
    def __init__(self, backend: Planner | FILMFMM | FILMExact, search: SearchConfig | None = None,
                 arrival: ArrivalConfig | None = None):
        self.backend = backend
        self.search = search or SearchConfig()
        self.arrival = arrival or ArrivalConfig()
        self.reset()

    @classmethod
    def from_config(cls, spec: BaseModel | dict, **context: Any) -> "FILMPlanner":
        return cls(build_planner(spec, **context))

    def reset(self, episode_info: dict | None = None) -> None:
        info = episode_info or {}
        self.episode = EpisodeContext(instruction_of(info), str(info.get("instruction", "")).strip(),
                                      str(info.get("next_step", "")).strip(), list(info.get("categories", [])),
                                      info.get("goal_type"))
        self.route = RouteState()
        self.contact = ContactMap()
        self.searching = SearchState()
        self.arriving = ArrivalState()
        self.stats = {"replans": 0, "denoiser_calls": 0, "planning_seconds": 0.0, "repairs": 0, "ranker_overrides": 0}
        if self.film_native:
            self.backend.reset()
        else:
            self.backend.reset(info)

    @property
    def film_native(self) -> bool:
        """The backend plans on FILM's own inputs and answers FILM's action ids."""
        return bool(getattr(self.backend, "acts_on_film_inputs", False))

    @property
    def plan_obj(self) -> Plan | None:
        """The grid backend's latest plan (pictures draw it)."""
        return self.route.plan

    @property
    def blocked(self) -> np.ndarray | None:
        return self.contact.blocked

    def plan(self, planner_inputs: dict) -> int:
        """FILM's action id for this step."""
        started = time.perf_counter()
        (cell, heading) = pose_to_cell(planner_inputs["pose_pred"])
        if self.episode.instruction_heading is None:
            self.episode.instruction_heading = heading
            self.episode.start_cell = (cell[0] // FILM_CELLS, cell[1] // FILM_CELLS)
        if self.film_native:
            action, _ = self.backend.act(planner_inputs, cell, heading)
        else:
            action = self._grid_step(planner_inputs, cell, heading)
        self.contact.last_move = (cell, int(action))
        self.stats["planning_seconds"] += time.perf_counter() - started
        return action

    # -- grid backends on the 48 x 48 canvas ---------------------------------------------------
    def _grid_step(self, inputs: dict, cell: tuple[int, int], heading: float) -> int:
        canvas_cell = (cell[0] // FILM_CELLS, cell[1] // FILM_CELLS)
        shape = tuple(s // FILM_CELLS for s in np.asarray(inputs["map_pred"]).shape)
        contact = self.contact
        if contact.visited is None or contact.visited.shape != shape:
            contact.visited, contact.blocked = np.zeros(shape, bool), np.zeros(shape, bool)
        contact.visited[canvas_cell] = True
        if contact.last_move == (cell, MOVE_AHEAD):  # the move failed into something the map has not seen
            o = np.radians(heading)
            ahead = (canvas_cell[0] + int(round(np.sin(o))), canvas_cell[1] + int(round(np.cos(o))))
            if in_grid(ahead, shape) and not contact.visited[ahead]:
                contact.blocked[ahead] = True
        ep = self.episode
        request = canvas_request(inputs, ep.categories, ep.instruction, contact.visited, ep.instruction_heading,
                                 contact.blocked)
        route = self.route
        while route.cells and route.cells[0] == canvas_cell:
            route.cells.pop(0)
        found = bool(inputs.get("found_goal"))
        if not found and self.search.strategy == "frontier":
            self.searching.found_before = False
            if route.cells and request.passable[route.cells[0]]:
                return self._towards(route.cells[0], cell, heading)
            route.walk([], canvas_cell)
            return self._search(request, cell, heading, ask_backend=False)
        stale = (not route.cells and route.plan is None) or (found and not self.searching.found_before) or (
            bool(route.cells) and not request.passable[route.cells[0]])
        if not route.cells and route.end is not None and route.end != canvas_cell:
            stale = True  # pushed off the route: plan again from here
        self.searching.found_before = found
        if stale:
            self._replan(request)
            if self.arrival.direct_when_found and _goal_seen(inputs) is not None:
                route.walk([], canvas_cell)  # skip the painted route: _arrive walks to the stand
        if route.cells:
            return self._towards(route.cells[0], cell, heading)
        return self._arrive(request, inputs, cell, heading)

    def _replan(self, request: PlanRequest) -> None:
        if self.search.room_prior is not None and not self.searching.found_before and request.known_goal is None:
            request.known_goal = load_prior(self.search.room_prior).goal_channel(
                request, self.episode.goal_type, self.search.prior_sigma)
        if self.arrival.ground_instances and self.episode.goal_type and request.known_goal is None:
            request.known_goal = named_instances(request, self.episode.goal_type, self.episode.step_text,
                                                 self.arrival.ground_radius_cells)
        plan = self.backend.plan(request)
        self.route.follow(plan)
        self.stats["replans"] += 1
        self.stats["denoiser_calls"] += plan.denoiser_calls
        self.stats["repairs"] += plan.repairs

    def _arrive(self, request: PlanRequest, inputs: dict, cell: tuple[int, int], heading: float) -> int:
        """At the plan's end. With the goal object in sight: walk the last leg to the pose that
        reaches the instances the plan went for, face the way it says and stop. Without it (the
        plan went where the object was believed to be): the search of ``adapters/film/search.py``."""
        goal = _goal_seen(inputs)
        if goal is not None:
            turn = self._stop_look(request, heading)
            if turn is not None:
                return turn
            instances = weighted_instances(pool_max(goal, FILM_CELLS), goal, self.route.plan, request.agent, FILM_CELLS)
            instances = self._ranked(request, goal, instances)
            stand = stand_for(request.passable, request.agent, instances, heading, self.arrival.reach_m,
                              self.arrival.hedge_reach_m)
            if stand is not None:
                leg, facing = stand
                if not leg:
                    return face_heading(heading, facing)
                if self.arriving.last_legs < self.arrival.max_last_legs:
                    self.arriving.last_legs += 1
                    self.route.walk(leg)
                    return self._towards(self.route.cells[0], cell, heading)
            top = max(instances, key=lambda inst: inst.weight).mask
            return face_then_stop(goal & np.kron(top, np.ones((FILM_CELLS, FILM_CELLS), bool)), cell, heading)
        return self._search(request, cell, heading, ask_backend=True)

    def _ranked(self, request: PlanRequest, goal: np.ndarray, instances: list[Instance]) -> list[Instance]:
        """The instances with the ranker's first where it is sure of one (``ArrivalConfig.instance_ranker``),
        read from where the episode began, as its step describes the walk; an override is counted."""
        ep = self.episode
        if self.arrival.instance_ranker is None or not ep.goal_type or ep.start_cell is None:
            return instances
        parts, n = goal_instances(goal)
        if n < 2:
            return instances
        start = replace(request, agent=ep.start_cell, heading=int(round(ep.instruction_heading)) % 360)
        p = load_ranker(self.arrival.instance_ranker).probabilities(start, ep.goal_type, parts, n, ep.step,
                                                                   ep.next_step)
        best = int(np.argmax(p))
        if p[best] < self.arrival.ranker_confidence or (instances[0].mask & (parts == best + 1)).any():
            return instances
        self.stats["ranker_overrides"] += 1
        return put_first(instances, parts == best + 1, goal, FILM_CELLS)

    def _search(self, request: PlanRequest, cell: tuple[int, int], heading: float, ask_backend: bool) -> int:
        """The goal object is unseen: look around, ask the backend for a new plan (``ask_backend``, up to
        ``max_look_arounds`` times), then walk to the nearest frontier; stop when none is left."""
        searching = self.searching
        if searching.look_turns < 3:
            turn = self._look_turn(request, heading)
            if turn is not None:
                searching.look_turns += 1
                return turn
        searching.look_turns = 0
        if ask_backend and searching.look_arounds < self.search.max_look_arounds:
            searching.look_arounds += 1
            action = self._replan_and_go(request, cell, heading)
            if action is not None:
                return action
        elif ask_backend and not self.search.until_found:
            return STOP
        if request.observed is not None:
            leg = frontier_leg(request.passable, request.observed, request.agent)
            if leg:
                self.route.walk(leg)
                return self._towards(self.route.cells[0], cell, heading)
        return STOP

    def _stop_look(self, request: PlanRequest, heading: float) -> int | None:
        """With the goal object seen, a quarter turn before the last leg or the stop, towards the heading
        that would show the most unknown space (``ArrivalConfig.look_before_stop``); once those turns are
        over, a new plan from what they showed, so that its goal channel chooses among every instance now
        on the map. None: go on to the stop."""
        least = self.arrival.look_before_stop
        arriving = self.arriving
        if least and request.observed is not None and arriving.stop_looks < self.arrival.max_stop_looks:
            turn = _turn_to_look(request, heading, least)
            if turn is not None:
                arriving.stop_looks += 1
                arriving.looked_since_plan = True
                return turn
        if arriving.looked_since_plan:
            arriving.looked_since_plan = False
            self._replan(request)
            self.route.walk([], request.agent)
        return None

    def _look_turn(self, request: PlanRequest, heading: float) -> int | None:
        """A quarter turn of the look-around, or None when it is over: every turn left, or (with
        ``look_min_gain``) a turn towards the heading that still shows the most unknown space."""
        if not self.search.look_min_gain or request.observed is None:
            return ROTATE_LEFT
        return _turn_to_look(request, heading, self.search.look_min_gain)

    def _replan_and_go(self, request: PlanRequest, cell: tuple[int, int], heading: float) -> int | None:
        """A new plan from here and the first action along it; None when it does not move."""
        self._replan(request)
        return self._towards(self.route.cells[0], cell, heading) if self.route.cells else None

    @staticmethod
    def _towards(waypoint: tuple[int, int], cell: tuple[int, int], heading: float) -> int:
        """FILM's turn rule towards a canvas cell's centre, in FILM's 5 cm cells."""
        return turn_or_go(heading, cell, (waypoint[0] * FILM_CELLS + FILM_CELLS // 2, waypoint[1] * FILM_CELLS + FILM_CELLS // 2))
