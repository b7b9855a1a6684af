"""``planner.type=expert``: the world plays its own expert (ALFRED: the episode's expert actions, then
Stop; Kuka: the scripted IK pick-and-place). The upper-bound row of a table."""

from __future__ import annotations

from typing import Literal

from film_pip.config import TypedConfig
from film_pip.planners.base import Planner
from film_pip.types import Plan, PlanRequest


class ExpertConfig(TypedConfig):
    type: Literal["expert"] = "expert"


class ExpertPlanner(Planner):
    """A marker: a world with an expert plays it when it is handed this planner. It paints nothing."""

    config_class = ExpertConfig

    def __init__(self, config: ExpertConfig | None = None, **_: object):
        super().__init__(config or ExpertConfig())

    def plan(self, request: PlanRequest) -> Plan:
        raise TypeError("planner.type=expert paints no plan: only a world with an expert (kuka, alfred_nav) "
                        "can play it")
