"""The FILM planner slot: a drop-in for ``Sem_Exp_Env_Agent_Thor._plan`` (docs/architecture.md)."""

from adapters.film.planner import FILMPlanner

__all__ = ["FILMPlanner"]
