"""Frames -> FILM's accumulated top-down semantic map (240 x 240 cells of 5 cm by default).

    mapper = SemanticMapper(MapGeometry(), ["Apple", "Mug"], intrinsics)
    for depth, detections, cam_to_world in frames:
        mapper.update(depth, detections, cam_to_world)
    grid = mapper.grid          # obstacle, explored, semantic (C, S, S)

Layers only ever gain cells, as FILM's max-pooled map does. A detection whose label is not one of
the mapper's categories is skipped with one warning per label, never a crash.
"""

from __future__ import annotations

import logging

import numpy as np

from mapping.camera import Intrinsics
from mapping.frame import MapGeometry
from mapping.grid import SemanticGrid, pool_points
from mapping.pointcloud import depth_to_points, voxelize
from perception.base import Detections

logger = logging.getLogger(__name__)


class SemanticMapper:
    def __init__(self, geometry: MapGeometry, categories: list[str], intrinsics: Intrinsics,
                 band: tuple[float, float] = (0.15, 1.8), voxel: float = 0.025, max_range: float = 5.0):
        self.geometry, self.intrinsics = geometry, intrinsics
        self.categories = list(categories)
        self.index = {c: i for i, c in enumerate(self.categories)}
        self.band, self.voxel, self.max_range = band, voxel, max_range
        s = geometry.size
        self.grid = SemanticGrid(np.zeros((s, s), bool), np.zeros((s, s), bool),
                                 np.zeros((len(self.categories), s, s), bool))
        self._warned: set[str] = set()

    def pixel_labels(self, detections: Detections, shape: tuple[int, int]) -> np.ndarray:
        """(H, W) category ids, -1 where nothing was detected; higher scores paint last."""
        out = np.full(shape, -1, np.int64)
        for k in np.argsort(detections.scores, kind="stable"):
            label = detections.labels[k]
            if label not in self.index:
                if label not in self._warned:
                    self._warned.add(label)
                    logger.warning("detection label %r is not a map category (known: %s); skipped",
                                   label, ", ".join(self.categories))
                continue
            out[detections.masks[k]] = self.index[label]
        return out

    def frame_grid(self, depth: np.ndarray, detections: Detections | None, cam_to_world: np.ndarray) -> SemanticGrid:
        """One frame's layers, not yet accumulated."""
        points, pixels = depth_to_points(depth, self.intrinsics, cam_to_world, self.max_range)
        labels = None
        if detections is not None and len(detections.labels):
            labels = self.pixel_labels(detections, depth.shape).ravel()[pixels]
        points, labels = voxelize(points, self.voxel, labels)
        return pool_points(points, labels, self.geometry, len(self.categories), self.band)

    def update(self, depth: np.ndarray, detections: Detections | None, cam_to_world: np.ndarray) -> SemanticGrid:
        frame = self.frame_grid(depth, detections, cam_to_world)
        self.grid.obstacle |= frame.obstacle
        self.grid.explored |= frame.explored
        self.grid.semantic |= frame.semantic
        return frame
