"""Planner backends behind one interface (registry ``film_pip.planners``)."""

from film_pip.planners.base import Planner, build_planner

__all__ = ["Planner", "build_planner"]
