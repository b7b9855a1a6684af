"""The accumulated 5 cm map -> the planner's canvas: 25 cm cells of label ids, and their text
embeddings (H x W x C) gathered from a frozen table at the point of use.

The special label names are the planner core's (``film_pip.types.SPECIAL_LABELS``).
"""

from __future__ import annotations

import numpy as np

from film_pip.types import SPECIAL_LABELS
from mapping.grid import SemanticGrid


def pool_max(a: np.ndarray, k: int) -> np.ndarray:
    """Max over k x k blocks of the last two axes (a cell holds what any of its pixels holds)."""
    h, w = a.shape[-2] // k, a.shape[-1] // k
    a = a[..., : h * k, : w * k]
    return a.reshape(*a.shape[:-2], h, k, w, k).max(axis=(-3, -1))


def canvas_labels(grid: SemanticGrid, categories: list[str], pool: int) -> tuple[np.ndarray, list[str]]:
    """(H, W) label ids and their names: unknown where nothing was seen, obstacle, free, and the
    category of any detected object (objects sit on furniture, so they win over obstacle)."""
    names = list(dict.fromkeys(list(SPECIAL_LABELS) + list(categories)))
    ids = {n: i for i, n in enumerate(names)}
    obstacle, explored = pool_max(grid.obstacle, pool), pool_max(grid.explored, pool)
    labels = np.full(obstacle.shape, ids["free"], np.int64)
    labels[obstacle] = ids["obstacle"]
    if len(categories):
        semantic = pool_max(grid.semantic, pool)
        for k, name in enumerate(categories):
            labels[semantic[k]] = ids[name]
    labels[~explored] = ids["unknown"]
    return labels, names


def embed_canvas(labels: np.ndarray, names: list[str], encoder) -> np.ndarray:
    """(H, W, C) float32: each cell's label embedding from ``encoder.embed_labels(names)``."""
    table = np.asarray(encoder.embed_labels(names), dtype=np.float32)
    return table[labels]
