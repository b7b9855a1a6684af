"""FILM's geometry on ALFRED's 0.25 m grid: poses and moves (docs/worlds.md), the map frame, and
FILM_CELLS, the 5 cm FILM map cells along each side of a 25 cm canvas cell.

A pose is (x, z, rotation) with x, z multiples of 0.25 m. Rotation 0 faces +z, 90 faces +x.
MoveAhead moves 0.25 m along the heading; RotateLeft subtracts 90 and RotateRight adds 90.

The map frame follows FILM's ``get_sim_location`` (FILM x = THOR z, FILM y = -THOR x, o = -rotation),
so a 48 x 48 canvas cell (row, col) has row growing with -x and col growing with +z, and FILM's
"o = 0 faces +column, o = 90 faces +row" holds on the same arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STEP = 0.25
FILM_CELLS = 5  # FILM's 5 cm map cells per 25 cm canvas cell, along each side
MOVES = ("MoveAhead", "RotateLeft", "RotateRight")
ACTIONS = MOVES + ("Stop",)
# heading (rotation) -> (dx, dz) in grid units
_AHEAD = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}


@dataclass(frozen=True)
class Pose:
    """A pose on the grid: ix, iz in 0.25 m units, rotation in {0, 90, 180, 270}."""

    ix: int
    iz: int
    rotation: int

    @classmethod
    def from_metres(cls, x: float, z: float, rotation: float) -> "Pose":
        return cls(int(round(x / STEP)), int(round(z / STEP)), int(round(rotation / 90.0)) % 4 * 90)

    @property
    def x(self) -> float:
        return self.ix * STEP

    @property
    def z(self) -> float:
        return self.iz * STEP

    def as_dict(self) -> dict:
        return {"x": round(self.x, 4), "z": round(self.z, 4), "rotation": self.rotation}

    def ahead(self) -> "Pose":
        dx, dz = _AHEAD[self.rotation]
        return Pose(self.ix + dx, self.iz + dz, self.rotation)

    def turned(self, action: str) -> "Pose":
        delta = -90 if action == "RotateLeft" else 90
        return Pose(self.ix, self.iz, (self.rotation + delta) % 360)


def integrate(start: Pose, actions) -> list[Pose]:
    """The expert's poses: MoveAhead always moves it; Look* and interactions do not move it."""
    poses = [start]
    for action in actions:
        pose = poses[-1]
        if action == "MoveAhead":
            pose = pose.ahead()
        elif action in ("RotateLeft", "RotateRight"):
            pose = pose.turned(action)
        poses.append(pose)
    return poses


def heading_error(pose: Pose, x: float, z: float) -> float:
    """Degrees between the pose's heading and the direction to (x, z), in [0, 180]."""
    want = math.degrees(math.atan2(x - pose.x, z - pose.z))  # 0 = +z, 90 = +x, as rotation
    return abs((want - pose.rotation + 180.0) % 360.0 - 180.0)


@dataclass(frozen=True)
class MapFrame:
    """Places a size x size grid of 0.25 m cells on a floor plan: cell = (r0 - ix, iz - c0)."""

    r0: int
    c0: int
    size: int = 48

    @classmethod
    def around(cls, cells_ix_iz: np.ndarray, size: int = 48) -> "MapFrame":
        lo, hi = cells_ix_iz.min(0), cells_ix_iz.max(0)
        cx, cz = (lo + hi) // 2
        return cls(int(cx + size // 2), int(cz - size // 2), size)

    def cell(self, ix: int, iz: int) -> tuple[int, int]:
        return self.r0 - ix, iz - self.c0

    def cell_of(self, x: float, z: float) -> tuple[int, int]:
        r, c = self.cell(int(round(x / STEP)), int(round(z / STEP)))
        return int(np.clip(r, 0, self.size - 1)), int(np.clip(c, 0, self.size - 1))

    def sub_cell(self, x: float, z: float, parts: int = 5) -> tuple[int, int]:
        """Where (x, z) lies inside its cell, as (row, col) of a parts x parts subdivision: FILM's
        5 cm pixel of a 25 cm cell."""
        r, c = self.cell_of(x, z)
        fr = (self.r0 - x / STEP) - r + 0.5  # 0..1 down the rows of the cell
        fc = (z / STEP - self.c0) - c + 0.5
        return (int(np.clip(np.floor(fr * parts), 0, parts - 1)), int(np.clip(np.floor(fc * parts), 0, parts - 1)))

    def inside(self, cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < self.size and 0 <= cell[1] < self.size

    def film_o(self, rotation: int) -> int:
        """FILM's heading in degrees (0 = +col, 90 = +row) for an ALFRED rotation."""
        return (-rotation) % 360

    def rotation_of(self, film_o: float) -> int:
        return int(round(-film_o / 90.0)) % 4 * 90
