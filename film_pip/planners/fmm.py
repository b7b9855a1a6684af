"""Fast Marching on the known free space (scikit-fmm), with no learned parts.

When the target is on the map it goes there. In P-MO2G, before the target is seen, it goes to the
named reference; once the reference's surroundings are all observed, it explores the nearest
frontier that lies in the instructed compass direction from the reference.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
import skfmm

from film_pip.config import TypedConfig
from film_pip.grid import Cell, canonical_path, direction_vector, neighbours
from film_pip.planners.base import Planner, route_plan
from film_pip.types import Plan, PlanRequest


class FMMConfig(TypedConfig):
    type: Literal["fmm"] = "fmm"
    sector_degrees: float = 67.5  # how far off the instructed direction a frontier may lie
    reference_radius: int = 6  # reference counts as visited once this window around it is observed
    # (the world's goal_hints['view_radius'] overrides it: standing on the reference reveals exactly that)


def geodesic_distance(passable: np.ndarray, goal: Cell) -> np.ndarray:
    """FMM distance to ``goal`` over passable cells; inf where unreachable."""
    phi = np.ones(passable.shape)
    phi[goal] = -1.0
    mask = ~passable.copy()
    mask[goal] = False
    try:
        dist = skfmm.distance(np.ma.MaskedArray(phi, mask), dx=1.0)
    except ValueError:  # the goal is walled in: nothing else can reach it
        out = np.full(passable.shape, np.inf)
        out[goal] = 0.0
        return out
    return np.ma.filled(dist.astype(float), np.inf)


def descend(dist: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """Greedy 4-connected descent of the distance field; None if it gets stuck."""
    route, cur = [start], start
    for _ in range(dist.size):
        if cur == goal:
            return route
        best = min(neighbours(cur, dist.shape), key=lambda an: dist[an[1]])[1]
        if not dist[best] < dist[cur]:
            return None
        route.append(best)
        cur = best
    return None


class FMMPlanner(Planner):
    config_class = FMMConfig

    def __init__(self, config: FMMConfig | None = None, **_: object):
        super().__init__(config or FMMConfig())

    def _frontier_goal(self, request: PlanRequest, passable: np.ndarray) -> Cell | None:
        observed = request.observed if request.observed is not None else np.ones(request.shape, bool)
        frontier = []
        for r, c in zip(*np.nonzero(observed & passable)):
            if any(not observed[n] for _, n in neighbours((int(r), int(c)), request.shape)):
                frontier.append((int(r), int(c)))
        if not frontier:
            return None
        hints = request.goal_hints
        refs = request.cells_labelled(hints.get("reference", ""))
        if refs and hints.get("direction"):
            dr, dc = direction_vector(hints["direction"])
            ref = refs[0]
            cos_max = np.cos(np.radians(self.config.sector_degrees))
            in_sector = []
            for f in frontier:
                v = np.array([f[0] - ref[0], f[1] - ref[1]], float)
                n = np.linalg.norm(v)
                if n > 0 and (v @ np.array([dr, dc])) / n >= cos_max:
                    in_sector.append(f)
            frontier = in_sector or frontier
        dist = geodesic_distance(passable, request.agent)
        best = min(frontier, key=lambda f: dist[f])
        return best if np.isfinite(dist[best]) else None

    def _goal(self, request: PlanRequest, passable: np.ndarray) -> Cell | None:
        hints = request.goal_hints
        targets = request.cells_labelled(hints.get("target", ""))
        if targets:
            return targets[0]
        refs = request.cells_labelled(hints.get("reference", ""))
        if refs and request.observed is not None:
            ref, r = refs[0], int(hints.get("view_radius", self.config.reference_radius))
            window = request.observed[max(0, ref[0] - r): ref[0] + r + 1, max(0, ref[1] - r): ref[1] + r + 1]
            if not window.all() and request.agent != ref:
                return ref
        return self._frontier_goal(request, passable)

    def plan(self, request: PlanRequest) -> Plan:
        started = time.perf_counter()
        passable = request.passable.copy()
        passable[request.agent] = True
        goal = self._goal(request, passable)
        if goal is None:
            return route_plan(request, [request.agent], started, fallback=True)
        dist = geodesic_distance(passable, goal)
        if not np.isfinite(dist[request.agent]):
            return route_plan(request, [request.agent], started, fallback=True)
        route = descend(dist, request.agent, goal)
        repairs = 0
        if route is None:  # a saddle of the field: finish on the grid's own shortest path
            route, repairs = canonical_path(passable, request.agent, goal), 1
        return route_plan(request, route or [request.agent], started, repairs=repairs)
