"""The accumulated 5 cm map -> the planner's canvas: 25 cm cells of label ids, and their text
embeddings (H x W x C) gathered from a frozen table at the point of use.

The special label names are the planner core's (``film_pip.types.SPECIAL_LABELS``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from film_pip.types import AGENT, FREE, OBSTACLE, SPECIAL_LABELS, UNKNOWN
from mapping.grid import SemanticGrid


def pool_max(a: np.ndarray, k: int) -> np.ndarray:
    """Max over k x k blocks of the last two axes (a cell holds what any of its pixels holds)."""
    h, w = a.shape[-2] // k, a.shape[-1] // k
    a = a[..., : h * k, : w * k]
    return a.reshape(*a.shape[:-2], h, k, w, k).max(axis=(-3, -1))


@dataclass
class CanvasLayers:
    """A map at the canvas' cells: what is an obstacle, what was seen, and one layer per category."""

    obstacle: np.ndarray  # (H, W) bool
    explored: np.ndarray  # (H, W) bool
    semantic: np.ndarray | None = None  # (K, H, W) bool, in the categories' order

    @classmethod
    def pooled(cls, obstacle: np.ndarray, explored: np.ndarray, semantic: np.ndarray | None,
               pool: int) -> "CanvasLayers":
        """Fine maps (bool, or FILM's floats where >= 0.5 is set) pooled to canvas cells of pool x pool."""
        def pooled(a):
            a = np.asarray(a)
            return pool_max(a if a.dtype == bool else a >= 0.5, pool)
        return cls(pooled(obstacle), pooled(explored), None if semantic is None else pooled(semantic))

    @classmethod
    def of_grid(cls, grid: SemanticGrid, pool: int) -> "CanvasLayers":
        return cls.pooled(grid.obstacle, grid.explored, grid.semantic, pool)


def label_canvas(layers: CanvasLayers, categories: list[str],
                 agent: tuple[int, int] | None = None) -> tuple[np.ndarray, list[str]]:
    """(H, W) label ids and their names: unknown where nothing was seen, obstacle, free, the agent's
    cell, and the category of any detected object (objects sit on furniture, so they win over obstacle)."""
    names = list(dict.fromkeys(list(SPECIAL_LABELS) + list(categories)))
    ids = {n: i for i, n in enumerate(names)}
    labels = np.full(layers.obstacle.shape, ids[FREE], np.int64)
    labels[layers.obstacle] = ids[OBSTACLE]
    if layers.semantic is not None:
        for k, name in enumerate(categories[: layers.semantic.shape[0]]):
            labels[layers.semantic[k]] = ids[name]
    if agent is not None:
        labels[agent] = ids[AGENT]
    labels[~layers.explored] = ids[UNKNOWN]
    return labels, names


def canvas_labels(grid: SemanticGrid, categories: list[str], pool: int) -> tuple[np.ndarray, list[str]]:
    """The canvas of a mapper's grid, pooled ``pool`` x ``pool``: ``label_canvas`` of its layers."""
    return label_canvas(CanvasLayers.of_grid(grid, pool), categories)


def embed_canvas(labels: np.ndarray, names: list[str], encoder) -> np.ndarray:
    """(H, W, C) float32: each cell's label embedding from ``encoder.embed_labels(names)``."""
    table = np.asarray(encoder.embed_labels(names), dtype=np.float32)
    return table[labels]
