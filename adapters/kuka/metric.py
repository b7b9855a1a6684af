"""Table 3's metric (docs/worlds.md): a constraint [top, bottom] holds when both cubes are released and at rest,
their xy offset is under half a cube, and top is 0.75 to 1.25 cube sizes above bottom."""

from __future__ import annotations

import math

from adapters.kuka.episodes import CUBE


def holds(top: tuple[float, float, float], bottom: tuple[float, float, float]) -> bool:
    dxy = math.hypot(top[0] - bottom[0], top[1] - bottom[1])
    dz = top[2] - bottom[2]
    return dxy < CUBE / 2 and 0.75 * CUBE <= dz <= 1.25 * CUBE


def satisfied(constraints: list[tuple[str, str]], blocks: dict[str, tuple[float, float, float]],
              held: str | None = None) -> int:
    """How many constraints hold; a cube still held satisfies none."""
    return sum(1 for t, b in constraints if held not in (t, b) and holds(blocks[t], blocks[b]))
