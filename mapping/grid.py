"""Height-band pooling of world points into top-down layers, FILM's way (a max over each column).

- explored: a cell with any point, at any height;
- obstacle: a cell with a point inside the obstacle band (above the floor, below the ceiling);
- semantic: one layer per label id, from labelled points at any height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapping.frame import MapGeometry


@dataclass
class SemanticGrid:
    obstacle: np.ndarray  # (S, S) bool
    explored: np.ndarray  # (S, S) bool
    semantic: np.ndarray  # (C, S, S) bool, one layer per category id


def pool_points(points: np.ndarray, labels: np.ndarray | None, geometry: MapGeometry, n_labels: int,
                band: tuple[float, float] = (0.15, 1.8)) -> SemanticGrid:
    """Pool world points (N, 3; Z up, floor at 0) into a SemanticGrid. ``labels`` holds a category id
    per point, -1 for none."""
    s = geometry.size
    rows, cols, inside = geometry.cells(points)
    explored = np.zeros((s, s), bool)
    explored[rows[inside], cols[inside]] = True
    in_band = inside & (points[:, 2] >= band[0]) & (points[:, 2] <= band[1])
    obstacle = np.zeros((s, s), bool)
    obstacle[rows[in_band], cols[in_band]] = True
    semantic = np.zeros((n_labels, s, s), bool)
    if labels is not None and n_labels:
        sel = inside & (labels >= 0) & (labels < n_labels)
        semantic[labels[sel], rows[sel], cols[sel]] = True
    return SemanticGrid(obstacle, explored, semantic)
