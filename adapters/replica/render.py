"""Pictures of the egocentric pipeline: the camera frame beside the growing map and the painted plan,
the map cropped to what the episode explored, with a legend, the instruction and the target on every frame."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from adapters.replica.palette import replica_colour
from film_pip.viz import captioned
from mapping.grid import SemanticGrid

UNSEEN, FREE, OBSTACLE = (190, 190, 190), (255, 255, 255), (60, 60, 60)
PATH, GOAL, AGENT, TARGET = (230, 40, 200), (250, 160, 0), (30, 80, 255), (220, 0, 0)


@dataclass
class MapSnapshot:
    """One frame's map at cell resolution, kept until the episode's explored area (the crop) is known."""

    colours: np.ndarray  # (S, S, 3) uint8
    goal_mask: np.ndarray  # (S, S) bool: cells of the target's class
    agent: tuple[int, int]
    heading: float


def snapshot(grid: SemanticGrid, categories: list[str], goal_type: str | None, agent: tuple[int, int],
             heading: float, path_map: np.ndarray | None = None, goal_map: np.ndarray | None = None) -> MapSnapshot:
    """Unseen grey, free white, obstacles dark, objects in their class colour, the painted path magenta
    and the painted goal orange (the canvas channels are 5x coarser than FILM's map)."""
    s = grid.explored.shape[0]
    img = np.empty((s, s, 3), np.uint8)
    img[:] = UNSEEN
    img[grid.explored] = FREE
    img[grid.obstacle] = OBSTACLE
    for k, name in enumerate(categories):
        img[grid.semantic[k]] = (np.array(replica_colour(name)) * 255).astype(np.uint8)
    for channel, colour, weight in ((path_map, PATH, 0.5), (goal_map, GOAL, 0.6)):
        if channel is not None:
            up = np.kron(np.asarray(channel) >= 0.5, np.ones((s // channel.shape[0],) * 2, bool))
            img[up] = ((1 - weight) * img[up] + weight * np.array(colour)).astype(np.uint8)
    goal = grid.semantic[categories.index(goal_type)].copy() if goal_type in categories else np.zeros((s, s), bool)
    return MapSnapshot(img, goal, agent, heading)


def explored_box(mapped: np.ndarray, cells: list[tuple[int, int]], margin: int = 12,
                 smallest: int = 48) -> tuple[int, int, int, int]:
    """A square (row0, row1, col0, col1) holding the ``mapped`` cells (obstacles and objects: the free
    floor seen far off does not widen it; their 1st to 99th percentile, so neither do stray depth rays)
    and ``cells`` (the agent's), plus ``margin``."""
    s = mapped.shape[0]
    rows, cols = np.nonzero(mapped)
    at_r, at_c = [float(c[0]) for c in cells], [float(c[1]) for c in cells]
    if rows.size:
        at_r += list(np.percentile(rows, [1, 99]))
        at_c += list(np.percentile(cols, [1, 99]))
    if not at_r:
        return 0, s, 0, s
    rows, cols = np.array(at_r), np.array(at_c)
    side = int(min(s, max(smallest, rows.max() - rows.min(), cols.max() - cols.min()) + 2 * margin))
    r0 = int(np.clip((rows.min() + rows.max()) // 2 - side // 2, 0, s - side))
    c0 = int(np.clip((cols.min() + cols.max()) // 2 - side // 2, 0, s - side))
    return r0, r0 + side, c0, c0 + side


def map_image(snap: MapSnapshot, box: tuple[int, int, int, int], size: int = 300) -> np.ndarray:
    """(size, size, 3) uint8: the snapshot inside ``box``, the target's class outlined in red, the agent
    as a blue arrow."""
    r0, r1, c0, c1 = box
    img = cv2.resize(snap.colours[r0:r1, c0:c1], (size, size), interpolation=cv2.INTER_NEAREST)
    scale = size / (r1 - r0)
    mask = cv2.resize(snap.goal_mask[r0:r1, c0:c1].astype(np.uint8), (size, size), interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(img, contours, -1, TARGET, 2)
    centre = np.array([(snap.agent[1] - c0 + 0.5) * scale, (snap.agent[0] - r0 + 0.5) * scale])
    # FILM's heading: 0 = +column, 90 = +row
    tip = centre + 12 * np.array([np.cos(np.radians(snap.heading)), np.sin(np.radians(snap.heading))])
    cv2.arrowedLine(img, tuple(int(v) for v in centre), tuple(int(v) for v in tip), AGENT, 2, tipLength=0.5)
    return img


def legend(categories: list[str], goal_type: str | None, grid: SemanticGrid) -> list[tuple[str, tuple[int, int, int]]]:
    """The map's colours: its fixed ones, then each class that is on the map."""
    on_map = [name for k, name in enumerate(categories) if grid.semantic[k].any()]
    base = [("unseen", UNSEEN), ("free", FREE), ("obstacle", OBSTACLE), ("painted path", PATH),
            ("painted goal", GOAL), ("agent", AGENT), (f"target: {goal_type}", TARGET)]
    return base + [(name, tuple(int(255 * v) for v in replica_colour(name))) for name in on_map]


def panel(rgb: np.ndarray, map_img: np.ndarray, lines: list[str],
          key: list[tuple[str, tuple[int, int, int]]] = ()) -> np.ndarray:
    """The camera frame and the map side by side, above the legend and the caption ``lines``."""
    h = max(rgb.shape[0], map_img.shape[0])
    pad = lambda a: np.pad(a, ((0, h - a.shape[0]), (0, 0), (0, 0)), constant_values=255)  # noqa: E731
    row = np.hstack([pad(rgb), np.full((h, 6, 3), 255, np.uint8), pad(map_img)])
    return captioned(row, lines, list(key))
