"""The FILM planner slot: a drop-in for ``Sem_Exp_Env_Agent_Thor._plan`` (DESIGN.md 5)."""

from adapters.film.planner import FILMPlanner

__all__ = ["FILMPlanner"]
