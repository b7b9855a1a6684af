"""On-the-fly planning (the paper's Algorithm 1), run for many episodes in lockstep.

Each round, every episode that needs a plan asks for one and the planner answers them in one
batch; then every episode executes the next move of its route. An episode replans:
- ``trigger: always``: every ``replan_every`` executed moves (``replan_every: 1`` is Algorithm 1);
- ``trigger: changed``: when a move revealed the target or an obstacle on the remaining route;
- in both, when its route has run out, or the next move would enter a cell now known to be blocked.
With ``shots: n`` the episode gets n plans and executes each to its end (Table 5's 1-shot, 2-shot).

A replan is warm (the planner may start from the previous plan) unless the last move revealed the
target (``cold_on_target_seen``) or the previous plan gave no move at all: then it starts afresh,
up to ``retries`` times in a row, before the agent stops.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from film_pip.config import OnTheFlyConfig
from film_pip.grid import Cell, step_cell
from film_pip.planners.base import Planner
from film_pip.types import Plan, PlanRequest


class GridTask(Protocol):
    agent: Cell

    @property
    def done(self) -> bool: ...

    def plan_request(self, previous: Plan | None = None) -> PlanRequest: ...

    def is_known_blocked(self, cell: Cell) -> bool: ...

    def step(self, action: int) -> dict: ...


@dataclass
class RunStats:
    replans: int = 0
    denoiser_calls: int = 0
    planning_seconds: float = 0.0
    repairs: int = 0
    fallbacks: int = 0
    refused_moves: int = 0  # a route's next move into a cell known to be blocked: refused, and replanned
    stopped: bool = False  # the planner gave no move, so the agent stopped short
    first_plan: Plan | None = None
    last_plan: Plan | None = None


def _route_hit(route: list[int], start: Cell, mask: np.ndarray) -> bool:
    cell = start
    for action in route:
        cell = step_cell(cell, action)
        if 0 <= cell[0] < mask.shape[0] and 0 <= cell[1] < mask.shape[1] and mask[cell]:
            return True
    return False


def run_lockstep(tasks: list[GridTask], planner: Planner, cfg: OnTheFlyConfig) -> list[RunStats]:
    n = len(tasks)
    stats = [RunStats() for _ in range(n)]
    routes: list[list[int]] = [[] for _ in range(n)]
    need = [True] * n
    fresh = [False] * n  # a plan was made this round and nothing executed yet
    since = [0] * n
    cold = [False] * n  # the next plan must not start from the previous one
    retries = [0] * n
    while True:
        active = [i for i in range(n) if not tasks[i].done and not stats[i].stopped]
        if not active:
            return stats
        want = [i for i in active if need[i]]
        if want:
            plans = planner.plan_batch([
                tasks[i].plan_request(previous=None if cold[i] else stats[i].last_plan) for i in want])
            for i, plan in zip(want, plans):
                s = stats[i]
                s.replans += 1
                s.denoiser_calls += plan.denoiser_calls
                s.planning_seconds += plan.seconds
                s.repairs += plan.repairs
                s.fallbacks += int(plan.fallback)
                s.first_plan = s.first_plan or plan
                s.last_plan = plan
                routes[i], need[i], fresh[i], since[i], cold[i] = list(plan.actions), False, True, 0, False
        for i in active:
            task, s = tasks[i], stats[i]
            out_of_shots = cfg.shots is not None and s.replans >= cfg.shots
            blocked = bool(routes[i]) and task.is_known_blocked(step_cell(task.agent, routes[i][0]))
            s.refused_moves += int(blocked)
            if not routes[i] or blocked:
                if out_of_shots:
                    s.stopped = True
                elif fresh[i] and (cfg.shots is not None or retries[i] >= cfg.retries):
                    s.stopped = True  # fresh plans that cannot move: stop, as the world's Stop
                else:
                    retries[i] += int(fresh[i])
                    cold[i] = cold[i] or fresh[i]
                    need[i] = True
                continue
            action = routes[i].pop(0)
            info = task.step(action)
            fresh[i], retries[i] = False, 0
            since[i] += 1
            if cfg.shots is not None:
                continue
            if info.get("target_revealed") and cfg.cold_on_target_seen:
                cold[i] = need[i] = True
            if cfg.trigger == "always" and since[i] >= cfg.replan_every:
                need[i] = True
            elif cfg.trigger == "changed" and (
                info.get("target_revealed")
                or _route_hit(routes[i], task.agent, info.get("obstacles_revealed", np.zeros((1, 1), bool)))
            ):
                need[i] = True
