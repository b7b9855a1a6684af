"""One step of the egocentric pipeline (docs/architecture.md): frame -> perception -> mapping -> FILM's
``planner_inputs``, with the time each stage took.

The modules come from config sections through the registries (``film_pip.detectors``,
``film_pip.depth``), so a detector from another package plugs in by ``type:`` alone.
"""

from __future__ import annotations

import time
from collections import defaultdict
from typing import Any

import numpy as np
from pydantic import BaseModel

from adapters.film.geometry import FILM_CELLS, MapFrame, Pose
from adapters.replica.scene import film_geometry
from film_pip import registry
from film_pip.config import typed_config
from mapping import Intrinsics, SemanticMapper, camera_to_world
from mapping.canvas import CanvasLayers



def build_module(section: str, reg: registry.Registry, spec: BaseModel | dict[str, Any]):
    """A perception module from its config section (validated; errors name the key)."""
    config = spec if isinstance(spec, BaseModel) else typed_config(section, reg, spec)
    return reg.get(config.type).from_config(config)


class Pipeline:
    """Perception and mapping of one episode. ``step(rgb, depth, pose, **frame)`` returns FILM's
    planner_inputs for the map so far."""

    def __init__(self, detector, depth_source, frame: MapFrame, intrinsics: Intrinsics, categories: list[str],
                 goal_type: str | None, camera_height: float = 1.55, horizon_deg: float = 45.0,
                 band: tuple[float, float] = (0.15, 1.8), voxel: float = 0.025, max_range: float = 5.0):
        self.detector, self.depth_source = detector, depth_source
        self.frame, self.intrinsics = frame, intrinsics
        self.categories, self.goal_type = list(categories), goal_type
        self.camera_height, self.horizon_deg = camera_height, horizon_deg
        self.geometry = film_geometry(frame, FILM_CELLS)
        self.mapper = SemanticMapper(self.geometry, self.categories, intrinsics, band, voxel, max_range)
        self.seconds: dict[str, float] = defaultdict(float)
        self.steps = 0

    def step(self, rgb: np.ndarray, depth_raw: np.ndarray, pose: Pose, **frame) -> dict:
        t0 = time.perf_counter()
        detections = self.detector(rgb, **frame)
        depth = self.depth_source(rgb, depth_raw)
        t1 = time.perf_counter()
        cam = camera_to_world((pose.x, pose.z, self.camera_height), pose.rotation, self.horizon_deg)
        self.mapper.update(depth, detections, cam)
        inputs = self.planner_inputs(pose)
        t2 = time.perf_counter()
        self.seconds["perception"] += t1 - t0
        self.seconds["mapping"] += t2 - t1
        self.steps += 1
        return inputs

    def planner_inputs(self, pose: Pose) -> dict:
        """FILM's planner_inputs from the accumulated map, with FILM's pose of the agent's cell."""
        grid = self.mapper.grid
        size = self.geometry.size
        goal = np.zeros((size, size), np.float32)
        if self.goal_type in self.mapper.index:
            goal = grid.semantic[self.mapper.index[self.goal_type]].astype(np.float32)
        r, c = self.frame.cell(pose.ix, pose.iz)
        half = FILM_CELLS // 2
        return {
            "map_pred": grid.obstacle.astype(np.float32), "exp_pred": grid.explored.astype(np.float32),
            "pose_pred": np.array([(c * FILM_CELLS + half) * 0.05, (r * FILM_CELLS + half) * 0.05,
                                   self.frame.film_o(pose.rotation), 0, size, 0, size], np.float32),
            "goal": goal, "found_goal": int(goal.any()), "wait": False,
            "sem_map_pred": grid.semantic.astype(np.float32),
            "canvas": CanvasLayers.of_grid(grid, FILM_CELLS),  # mapping's canvas, for grid backends
        }

    def ms_per_step(self) -> dict[str, float]:
        return {k: round(1000.0 * v / max(self.steps, 1), 2) for k, v in self.seconds.items()}
