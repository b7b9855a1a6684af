"""A planner plugin: walk to the nearest cell whose label the instruction names.

It reads only what every planner sees (the label map, the passable cells, the instruction), so it
works in any world whose labels are words of its instructions. No learning: a baseline to compare with.
"""

from __future__ import annotations

import re
import time
from typing import Literal

import numpy as np

from film_pip.config import TypedConfig
from film_pip.grid import bfs_distances, canonical_path
from film_pip.planners.base import Planner, route_plan
from film_pip.types import Plan, PlanRequest


class NearestNamedConfig(TypedConfig):
    type: Literal["nearest_named"] = "nearest_named"


def named_labels(instruction: str, label_names: list[str]) -> list[int]:
    """Ids of the labels the instruction names as whole words; the longest names win ('red key' over 'key')."""
    text = " " + re.sub(r"[^a-z0-9 ]+", " ", instruction.lower()) + " "
    found = [(len(n), i) for i, n in enumerate(label_names) if n and f" {n.lower()} " in text]
    if not found:
        return []
    longest = max(length for length, _ in found)
    return [i for length, i in found if length == longest]


class NearestNamedPlanner(Planner):
    config_class = NearestNamedConfig

    def __init__(self, config: NearestNamedConfig | None = None, **_: object):
        super().__init__(config or NearestNamedConfig())

    def plan(self, request: PlanRequest) -> Plan:
        started = time.perf_counter()
        wanted = named_labels(request.instruction, request.label_names)
        targets = np.isin(request.labels, wanted) if wanted else np.zeros(request.shape, dtype=bool)
        # an object's cell may itself be blocked: the route may end on it
        passable = request.passable | targets
        dist = bfs_distances(passable, request.agent)
        reach = np.where(targets & (dist >= 0), dist, np.inf).astype(float)
        if not np.isfinite(reach).any():
            return route_plan(request, [request.agent], started, fallback=True)
        goal = tuple(int(v) for v in np.unravel_index(np.argmin(reach), reach.shape))
        return route_plan(request, canonical_path(passable, request.agent, goal) or [request.agent], started)
