"""Back-projection and height-band pooling into a top-down grid (numpy; open3d joins with the
egocentric pipeline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def backproject(depth: np.ndarray, fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """(H, W) metric depth -> (N, 3) camera-frame points (x right, y down, z forward).

    NaN pixels (invalid depth) produce no point.
    """
    h, w = depth.shape
    v, u = np.mgrid[0:h, 0:w]
    valid = np.isfinite(depth)
    z = depth[valid]
    x = (u[valid] - cx) * z / fx
    y = (v[valid] - cy) * z / fy
    return np.stack([x, y, z], axis=1)


@dataclass
class SemanticGrid:
    """Top-down layers: obstacle (points in the obstacle height band), explored (any height) and
    one boolean layer per semantic label."""

    obstacle: np.ndarray
    explored: np.ndarray
    semantic: dict[str, np.ndarray]


def pool_points(points: np.ndarray, labels: list[str] | np.ndarray | None, shape: tuple[int, int],
                cell: float, origin: tuple[float, float], band: tuple[float, float]) -> SemanticGrid:
    """Pool world points (x, y-up, z) into cells: max over the height column of each cell.

    ``origin`` is the world (x, z) of cell (0, 0)'s corner; rows grow with z, columns with x.
    """
    cols = np.floor((points[:, 0] - origin[0]) / cell).astype(int)
    rows = np.floor((points[:, 2] - origin[1]) / cell).astype(int)
    inside = (rows >= 0) & (rows < shape[0]) & (cols >= 0) & (cols < shape[1])
    explored = np.zeros(shape, dtype=bool)
    explored[rows[inside], cols[inside]] = True
    in_band = inside & (points[:, 1] >= band[0]) & (points[:, 1] <= band[1])
    obstacle = np.zeros(shape, dtype=bool)
    obstacle[rows[in_band], cols[in_band]] = True
    semantic: dict[str, np.ndarray] = {}
    if labels is not None:
        labels = np.asarray(labels, dtype=object)
        for name in sorted(set(labels[inside]) - {None, ""}):
            layer = np.zeros(shape, dtype=bool)
            sel = inside & (labels == name)
            layer[rows[sel], cols[sel]] = True
            semantic[str(name)] = layer
    return SemanticGrid(obstacle, explored, semantic)
