"""Pictures of the egocentric pipeline: the camera frame beside the growing map and the painted plan."""

from __future__ import annotations

import cv2
import numpy as np

from adapters.replica.palette import replica_colour
from mapping.grid import SemanticGrid

UNSEEN, FREE, OBSTACLE = (190, 190, 190), (255, 255, 255), (60, 60, 60)


def map_image(grid: SemanticGrid, categories: list[str], goal_type: str | None, agent: tuple[int, int],
              heading: float, path_map: np.ndarray | None = None, goal_map: np.ndarray | None = None,
              size: int = 300) -> np.ndarray:
    """(size, size, 3) uint8: unseen grey, free white, obstacles dark, objects in their class colour
    (the goal class outlined in red), the painted path in magenta, the agent as a blue arrow."""
    s = grid.explored.shape[0]
    img = np.empty((s, s, 3), np.uint8)
    img[:] = UNSEEN
    img[grid.explored] = FREE
    img[grid.obstacle] = OBSTACLE
    for k, name in enumerate(categories):
        img[grid.semantic[k]] = (np.array(replica_colour(name)) * 255).astype(np.uint8)
    if path_map is not None:  # canvas channels are 5x coarser than FILM's map
        up = np.kron(np.asarray(path_map) >= 0.5, np.ones((s // path_map.shape[0],) * 2, bool))
        img[up] = (0.5 * img[up] + 0.5 * np.array([230, 40, 200])).astype(np.uint8)
    if goal_map is not None:
        up = np.kron(np.asarray(goal_map) >= 0.5, np.ones((s // goal_map.shape[0],) * 2, bool))
        img[up] = (0.4 * img[up] + 0.6 * np.array([250, 160, 0])).astype(np.uint8)
    img = cv2.resize(img, (size, size), interpolation=cv2.INTER_NEAREST)
    scale = size / s
    if goal_type in categories:
        mask = cv2.resize(grid.semantic[categories.index(goal_type)].astype(np.uint8), (size, size),
                          interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(img, contours, -1, (220, 0, 0), 2)
    centre = np.array([(agent[1] + 0.5) * scale, (agent[0] + 0.5) * scale])
    # FILM's heading: 0 = +column, 90 = +row
    tip = centre + 12 * np.array([np.cos(np.radians(heading)), np.sin(np.radians(heading))])
    cv2.arrowedLine(img, tuple(int(v) for v in centre), tuple(int(v) for v in tip), (30, 80, 255), 2, tipLength=0.5)
    return img


def panel(rgb: np.ndarray, map_img: np.ndarray, caption: str) -> np.ndarray:
    """The camera frame and the map side by side, with a caption strip."""
    h = max(rgb.shape[0], map_img.shape[0])
    pad = lambda a: np.pad(a, ((0, h - a.shape[0]), (0, 0), (0, 0)), constant_values=255)  # noqa: E731
    row = np.hstack([pad(rgb), np.full((h, 6, 3), 255, np.uint8), pad(map_img)])
    strip = np.full((28, row.shape[1], 3), 255, np.uint8)
    cv2.putText(strip, caption[:90], (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([row, strip])
