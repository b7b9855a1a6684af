"""The planner's top-down canvas of the Kuka workspace: 24 x 24 cells of 2.5 cm (half a cube).

The canvas is square, 0.60 m on a side, centred on the block workspace (x 0.40-0.70, y -0.30-0.30,
robot base at the origin): row = x, column = y. Each cell is labelled with the colour of the
topmost cube over it, or ``free``.
"""

from __future__ import annotations

import numpy as np

from adapters.kuka.episodes import CUBE

SIZE = 24
CELL_M = 0.025
X0, Y0 = 0.55 - SIZE * CELL_M / 2, 0.0 - SIZE * CELL_M / 2  # the canvas' corner (row 0, column 0)

Cell = tuple[int, int]


def cell_of(x: float, y: float) -> Cell:
    r = int(np.clip(np.floor((x - X0) / CELL_M), 0, SIZE - 1))
    c = int(np.clip(np.floor((y - Y0) / CELL_M), 0, SIZE - 1))
    return r, c


def centre_of(cell: Cell) -> tuple[float, float]:
    return X0 + (cell[0] + 0.5) * CELL_M, Y0 + (cell[1] + 0.5) * CELL_M


def table_corner(cell: Cell) -> tuple[float, float]:
    """Where a cube set down on the plane at ``cell`` goes: the corner ``cell`` shares with the cell
    diagonally after it, so that it covers 2 x 2 cells like any other cube."""
    x, y = centre_of(cell)
    return x + CELL_M / 2, y + CELL_M / 2


def table_cell(x: float, y: float) -> Cell:
    """The cell ``table_corner`` turns into the corner (x, y)."""
    return cell_of(x - CELL_M / 2, y - CELL_M / 2)


def level_of(z: float) -> int:
    """Stack level of a cube whose centre is at height ``z``: 0 on the plane."""
    return max(0, int(round((z - CUBE / 2) / CUBE)))


def block_at(blocks: dict[str, tuple[float, float, float]], cell: Cell, radius_cells: float = 1.5) -> str | None:
    """The topmost cube within ``radius_cells`` of ``cell``'s centre, nearest first on ties."""
    cx, cy = centre_of(cell)
    near = [(round(z, 3), -((x - cx) ** 2 + (y - cy) ** 2), n) for n, (x, y, z) in blocks.items()
            if ((x - cx) ** 2 + (y - cy) ** 2) ** 0.5 <= radius_cells * CELL_M]
    return max(near)[2] if near else None


def support_at(blocks: dict[str, tuple[float, float, float]], moving: str, cell: Cell) -> str | None:
    """The cube that ``moving`` would be set on at ``cell``: the topmost other one there, if any."""
    return block_at({n: v for n, v in blocks.items() if n != moving}, cell)


FREE = "free"


def label_name(colour: str) -> str:
    return f"{colour} cube"


def footprint(x: float, y: float) -> list[Cell]:
    """The canvas cells whose centres lie under a cube centred at (x, y): 2 x 2 for a 5 cm cube."""
    half = CUBE / 2
    r0, c0 = cell_of(x - half, y - half)
    r1, c1 = cell_of(x + half, y + half)
    return [(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)
            if abs(centre_of((r, c))[0] - x) < half and abs(centre_of((r, c))[1] - y) < half]


def label_canvas(blocks: dict[str, tuple[float, float, float]]) -> tuple[np.ndarray, list[str]]:
    """(24, 24) label ids and their names: each cell shows the topmost cube over it, else free."""
    names = [FREE] + [label_name(c) for c in sorted(blocks)]
    ids = {n: i for i, n in enumerate(names)}
    labels = np.zeros((SIZE, SIZE), np.int64)
    for colour, (x, y, _z) in sorted(blocks.items(), key=lambda kv: kv[1][2]):  # low to high: top wins
        for cell in footprint(x, y):
            labels[cell] = ids[label_name(colour)]
    return labels, names
