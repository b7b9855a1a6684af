"""The upper bound: the expert's shortest path on the full, true map.

It reads ``request.privileged`` (the true passable map and target cell), which worlds fill for
this purpose only; no other backend looks at it.
"""

from __future__ import annotations

import time
from typing import Literal

from film_pip.config import TypedConfig
from film_pip.grid import canonical_path
from film_pip.planners.base import Planner, route_plan
from film_pip.types import Plan, PlanRequest


class OracleConfig(TypedConfig):
    type: Literal["oracle"] = "oracle"


class OraclePlanner(Planner):
    config_class = OracleConfig

    def __init__(self, config: OracleConfig | None = None, **_: object):
        super().__init__(config or OracleConfig())

    def plan(self, request: PlanRequest) -> Plan:
        started = time.perf_counter()
        priv = request.privileged
        if "passable" not in priv or "target_cell" not in priv:
            raise ValueError("the oracle needs request.privileged['passable'] and ['target_cell']")
        route = canonical_path(priv["passable"], request.agent, tuple(priv["target_cell"]))
        return route_plan(request, route or [request.agent], started, fallback=route is None)
