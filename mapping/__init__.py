"""Mapping: depth + pose + detections -> point cloud -> z-max-pooled semantic grid -> canvas."""

from mapping.grid import SemanticGrid, backproject, pool_points

__all__ = ["SemanticGrid", "backproject", "pool_points"]
