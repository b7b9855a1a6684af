"""How good a reconstructed map is against the replica's truth.

- Obstacle IoU on FILM's 5 cm map and on the 25 cm canvas, over the cells the agent explored
  (what it never saw cannot be on its map).
- Semantic IoU per class on the canvas, over explored cells, for every class that is in the truth
  there or on the map.
- Target recall: once the target instance has been in view (at least ``min_pixels`` of it in a
  frame), is its class on the map at its canvas cell or a neighbour?
"""

from __future__ import annotations

import numpy as np

from adapters.film.geometry import FILM_CELLS
from mapping.canvas import pool_max
from mapping.grid import SemanticGrid


def iou(pred: np.ndarray, true: np.ndarray, region: np.ndarray) -> float | None:
    union = ((pred | true) & region).sum()
    return float((pred & true & region).sum() / union) if union else None


def map_scores(grid: SemanticGrid, categories: list[str], obstacle: np.ndarray, classes: dict[str, np.ndarray],
               pool: int = FILM_CELLS) -> dict:
    explored = grid.explored
    region = pool_max(explored, pool)
    semantic: dict[str, float] = {}
    for k, name in enumerate(categories):
        true = pool_max(classes.get(name, np.zeros_like(explored)) & explored, pool)
        pred = pool_max(grid.semantic[k], pool)
        score = iou(pred, true, region)
        if score is not None:
            semantic[name] = round(score, 4)
    return {
        "obstacle_iou": iou(grid.obstacle, obstacle, explored),
        "obstacle_iou_canvas": iou(pool_max(grid.obstacle, pool), pool_max(obstacle & explored, pool), region),
        "semantic_iou": semantic,
        "semantic_miou": float(np.mean(list(semantic.values()))) if semantic else None,
    }


def target_recalled(grid: SemanticGrid, categories: list[str], target_type: str, target_cell: tuple[int, int],
                    pool: int = FILM_CELLS) -> bool:
    if target_type not in categories:
        return False
    layer = pool_max(grid.semantic[categories.index(target_type)], pool)
    r, c = target_cell
    return bool(layer[max(r - 1, 0): r + 2, max(c - 1, 0): c + 2].any())


def map_statistics(grid: SemanticGrid, categories: list[str]) -> dict:
    """Cell counts of a map, for golden-file regression tests."""
    return {"explored": int(grid.explored.sum()), "obstacle": int(grid.obstacle.sum()),
            "semantic": {c: int(grid.semantic[k].sum()) for k, c in enumerate(categories) if grid.semantic[k].any()}}
