"""4-connected grid geometry shared by psi, the baselines and the grid-world experts.

Cells are (row, col); row 0 is the top. Actions: 0 up (r-1), 1 down (r+1), 2 left (c-1),
3 right (c+1).
"""

from __future__ import annotations

from collections import deque

import numpy as np

Cell = tuple[int, int]
MOVES: dict[int, Cell] = {0: (-1, 0), 1: (1, 0), 2: (0, -1), 3: (0, 1)}
ACTION_NAMES = {0: "up", 1: "down", 2: "left", 3: "right"}


def in_grid(cell: Cell, shape: tuple[int, int]) -> bool:
    return 0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]


def step_cell(cell: Cell, action: int) -> Cell:
    dr, dc = MOVES[action]
    return (cell[0] + dr, cell[1] + dc)


def move_action(a: Cell, b: Cell) -> int:
    delta = (b[0] - a[0], b[1] - a[1])
    for action, d in MOVES.items():
        if d == delta:
            return action
    raise ValueError(f"cells {a} and {b} are not 4-neighbours")


def neighbours(cell: Cell, shape: tuple[int, int]):
    for action in (0, 1, 2, 3):
        n = step_cell(cell, action)
        if in_grid(n, shape):
            yield action, n


def bfs_distances(passable: np.ndarray, source: Cell) -> np.ndarray:
    """Steps from ``source`` to every cell over passable cells; -1 where unreachable."""
    dist = np.full(passable.shape, -1, dtype=np.int32)
    if not in_grid(source, passable.shape):
        return dist
    dist[source] = 0
    queue = deque([source])
    while queue:
        cur = queue.popleft()
        for _, n in neighbours(cur, passable.shape):
            if dist[n] < 0 and passable[n]:
                dist[n] = dist[cur] + 1
                queue.append(n)
    return dist


def canonical_path(passable: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """The shortest 4-connected path, with ties broken the same way every time.

    At each step it prefers vertical moves (up, down) over horizontal ones while staying on a
    shortest path, so an open L-shaped route goes vertical first. A fixed rule makes the expert a
    function of the map, which a model can learn; random tie-breaking would blur the path channel.
    """
    dist = bfs_distances(passable | _mask_of(passable.shape, start), goal)
    if dist[start] < 0:
        return None
    path = [start]
    cur = start
    while cur != goal:
        for _, n in neighbours(cur, passable.shape):
            if dist[n] == dist[cur] - 1 and (passable[n] or n == goal):
                cur = n
                break
        path.append(cur)
    return path


def _mask_of(shape: tuple[int, int], cell: Cell) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    m[cell] = True
    return m


def path_actions(path: list[Cell]) -> list[int]:
    return [move_action(a, b) for a, b in zip(path, path[1:])]


def chebyshev(a: Cell, b: Cell) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


COMPASS = ["east", "northeast", "north", "northwest", "west", "southwest", "south", "southeast"]


def compass_direction(src: Cell, dst: Cell) -> str:
    """8-way compass direction from ``src`` to ``dst``; north is up (row decreasing)."""
    angle = np.degrees(np.arctan2(-(dst[0] - src[0]), dst[1] - src[1])) % 360.0
    return COMPASS[int(((angle + 22.5) % 360.0) // 45.0)]


def direction_vector(name: str) -> tuple[float, float]:
    """Unit (drow, dcol) of a compass direction."""
    angle = np.radians(COMPASS.index(name) * 45.0)
    return (-float(np.sin(angle)), float(np.cos(angle)))


def gaussian_blob(shape: tuple[int, int], center: tuple[int, int], sigma: float) -> np.ndarray:
    """A goal map: a Gaussian belief of width ``sigma`` cells around ``center``; one-hot at sigma 0."""
    rows = np.arange(shape[0])[:, None]
    cols = np.arange(shape[1])[None, :]
    d2 = (rows - center[0]) ** 2 + (cols - center[1]) ** 2
    return np.exp(-d2 / (2 * sigma * sigma)) if sigma > 0 else (d2 == 0).astype(float)


def turns_to_face_up(heading: float) -> int:
    """The ``np.rot90`` quarter turns that bring an agent's heading (FILM degrees: 0 = +col,
    90 = +row) to face up (-row): the canvas in the agent's frame, where "left" is always the same side."""
    return (int(round(heading / 90.0)) + 1) % 4


def line_cells(cell: Cell, rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells (rows, cols), shape (targets, n), that n evenly spaced samples of the line from ``cell``
    to each (fractional) target fall in, both ends included, and the samples' fractions t (1, n)."""
    t = np.linspace(0.0, 1.0, n)[None, :]
    r, c = np.asarray(rows)[:, None], np.asarray(cols)[:, None]
    return np.rint(cell[0] + (r - cell[0]) * t).astype(int), np.rint(cell[1] + (c - cell[1]) * t).astype(int), t
