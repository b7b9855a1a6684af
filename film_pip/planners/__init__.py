"""Planner backends behind one interface (registry ``film_pip.planners``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from film_pip.planners.base import CheckpointMismatchError, Planner, build_planner

if TYPE_CHECKING:
    from film_pip.config import ExperimentConfig

__all__ = ["EvalPlannerError", "Planner", "build_planner", "planner_for_eval"]


class EvalPlannerError(ValueError):
    """The config's planner cannot be built for an evaluation (a seed it cannot take, a missing checkpoint)."""


def planner_for_eval(cfg: ExperimentConfig) -> Planner:
    """The config's planner, with ``eval.seed`` (when set) as its seed."""
    planner_cfg = cfg.planner
    if cfg.eval.seed is not None:
        if "seed" not in type(planner_cfg).model_fields:
            raise EvalPlannerError(f"eval.seed: the {planner_cfg.type} planner draws nothing at random; "
                                   "leave eval.seed out")
        planner_cfg = planner_cfg.model_copy(update={"seed": cfg.eval.seed})
    try:
        return build_planner(planner_cfg)
    except (FileNotFoundError, CheckpointMismatchError) as err:
        raise EvalPlannerError(str(err)) from None
