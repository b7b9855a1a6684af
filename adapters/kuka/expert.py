"""The scripted expert's choice of the next pick-and-place, from any arrangement of the cubes.

From the expert's own states this is the next pair of the build order. After a wrong move (a cube
set on the wrong one) it is the first pair of the build order that does not hold yet and whose two
cubes are clear, so a misplaced cube goes straight to the cube it belongs on.
"""

from __future__ import annotations

from adapters.kuka.canvas import block_at, cell_of
from adapters.kuka.metric import holds

Blocks = dict[str, tuple[float, float, float]]


def is_clear(blocks: Blocks, name: str) -> bool:
    """Nothing stands on ``name``: it is the topmost cube over its own cell."""
    return block_at(blocks, cell_of(*blocks[name][:2])) == name


def next_pair(build_order: list[tuple[str, str]], blocks: Blocks) -> tuple[str, str]:
    """(top, bottom) to move next: the first open pair with both cubes clear, else the first open one
    (it cannot be done in one move), else the last pair when everything holds."""
    open_pairs = [(t, b) for t, b in build_order if not holds(blocks[t], blocks[b])]
    if not open_pairs:
        return build_order[-1]
    return next(((t, b) for t, b in open_pairs if is_clear(blocks, t) and is_clear(blocks, b)), open_pairs[0])
