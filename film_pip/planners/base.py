"""The planner interface: ``reset(episode_info)``, ``plan(PlanRequest) -> Plan``."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel

from film_pip import registry
from film_pip.grid import Cell, path_actions
from film_pip.types import Plan, PlanRequest


BUILTIN_DIR = Path(__file__).resolve().parent.parent / "checkpoints"


class CheckpointMismatchError(ValueError):
    """A checkpoint that the planner's config contradicts (one line: the folder and the field)."""


def checkpoint_folder(spec: str, what: str) -> Path:
    """``planner.checkpoint``: a folder, or ``builtin:NAME`` for a shipped one; it must hold a
    ``planner_config.json``."""
    path = BUILTIN_DIR / spec.split(":", 1)[1] if spec.startswith("builtin:") else Path(spec)
    if not (path / "planner_config.json").is_file():
        shipped = ", ".join(f"builtin:{d.parent.name}" for d in sorted(BUILTIN_DIR.glob("*/planner_config.json")))
        raise FileNotFoundError(f"planner.checkpoint={spec!r}: no {what} checkpoint at {path}; train one with "
                                f"`film-pip train CONFIG` or name a shipped one ({shipped})")
    return path


def required_checkpoint(config: BaseModel, what: str) -> Path:
    """The checkpoint folder of a planner that cannot plan without one."""
    if not getattr(config, "checkpoint", None):
        raise ValueError(f"planner.type={config.type}: set planner.checkpoint (train one with "
                         f"`film-pip train configs/{config.type}-mo1g.yaml`)")
    return checkpoint_folder(config.checkpoint, what)


class Planner(ABC):
    config_class: ClassVar[type[BaseModel]]

    def __init__(self, config: BaseModel):
        self.config = config

    def reset(self, episode_info: dict[str, Any] | None = None) -> None:
        """Called at the start of each episode; stateless planners need nothing."""

    @abstractmethod
    def plan(self, request: PlanRequest) -> Plan: ...

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        """Plans for many episodes at once. Learned backends batch their network calls."""
        return [self.plan(r) for r in requests]


def route_plan(request: PlanRequest, waypoints: list[Cell], started: float,
               repairs: int = 0, fallback: bool = False) -> Plan:
    """A Plan for a backend that computes its route directly (the path map is its raster)."""
    path_map = np.zeros(request.shape, dtype=np.float32)
    for cell in waypoints:
        path_map[cell] = 1.0
    goal_map = np.zeros(request.shape, dtype=np.float32)
    if waypoints:
        goal_map[waypoints[-1]] = 1.0
    return Plan(path_map=path_map, goal_map=goal_map, waypoints=list(waypoints),
                actions=path_actions(waypoints), seconds=time.perf_counter() - started,
                repairs=repairs, fallback=fallback)


def build_planner(spec: BaseModel | dict, **context: Any) -> Planner:
    if isinstance(spec, BaseModel):
        spec = spec.model_dump()
    cls = registry.planners.get(spec["type"])
    return cls(cls.config_class.model_validate(spec), **context)
