"""The scripted expert's choice of the next pick-and-place, from any arrangement of the cubes.

From the expert's own states this is the next pair of the build order. After a wrong move it plays
the blocks world's rule: a cube goes onto its own bottom once that bottom rests where it belongs
and both are clear; a clear cube that rests on the wrong one goes down on the table (a bottom cube
set on another, hiding it, cannot be mended any other way).
"""

from __future__ import annotations

import numpy as np

from adapters.kuka.canvas import CELL_M, SIZE, X0, Y0, block_at, cell_of, level_of
from adapters.kuka.episodes import MIN_SEPARATION, X_RANGE, Y_RANGE
from adapters.kuka.metric import holds

Blocks = dict[str, tuple[float, float, float]]
TABLE = None  # the support of a cube that goes down on the plane


def is_clear(blocks: Blocks, name: str) -> bool:
    """Nothing stands on ``name``: it is the topmost cube over its own cell."""
    return block_at(blocks, cell_of(*blocks[name][:2])) == name


def is_settled(build_order: list[tuple[str, str]], blocks: Blocks, name: str) -> bool:
    """``name`` rests where the constraints want it, and so does everything under it."""
    support = dict(build_order).get(name, TABLE)
    if support is TABLE:
        return level_of(blocks[name][2]) == 0
    return holds(blocks[name], blocks[support]) and is_settled(build_order, blocks, support)


def next_move(build_order: list[tuple[str, str]], blocks: Blocks) -> tuple[str, str | None]:
    """(cube, the cube to set it on, or ``TABLE``) to move next.

    The first open pair whose bottom is settled and whose two cubes are clear; else the first clear
    cube off the table that is not settled goes down on the table; else (nothing one move can mend)
    the first open pair; the last pair when everything holds.
    """
    open_pairs = [(t, b) for t, b in build_order if not holds(blocks[t], blocks[b])]
    if not open_pairs:
        return build_order[-1]
    for top, bottom in open_pairs:
        if is_settled(build_order, blocks, bottom) and is_clear(blocks, top) and is_clear(blocks, bottom):
            return top, bottom
    names = list(dict.fromkeys(n for pair in build_order for n in pair))
    for name in names:
        if is_clear(blocks, name) and level_of(blocks[name][2]) > 0 and not is_settled(build_order, blocks, name):
            return name, TABLE
    return open_pairs[0]


def table_spot(blocks: Blocks, name: str) -> tuple[float, float]:
    """Where ``name`` goes down on the table: the corner of four canvas cells (so the cube covers 2 x 2
    of them, as anywhere else) inside the workspace, at least the episodes' block spacing from every
    other cube, nearest to where ``name`` is now; the roomiest such corner if none is that far."""
    corners = np.arange(1, SIZE)  # between cells k - 1 and k
    xs, ys = X0 + corners * CELL_M, Y0 + corners * CELL_M
    eps = 1e-9
    gx, gy = np.meshgrid(xs[(xs >= X_RANGE[0] - eps) & (xs <= X_RANGE[1] + eps)],
                         ys[(ys >= Y_RANGE[0] - eps) & (ys <= Y_RANGE[1] + eps)], indexing="ij")
    others = [v[:2] for n, v in sorted(blocks.items()) if n != name]
    room = np.min([np.hypot(gx - x, gy - y) for x, y in others], axis=0)
    x, y = blocks[name][:2]
    away = np.hypot(gx - x, gy - y)
    score = np.where(room >= MIN_SEPARATION, -away, room - 1e3)
    k = np.unravel_index(int(np.argmax(score)), score.shape)
    return float(gx[k]), float(gy[k])
