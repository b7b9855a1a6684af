"""Where world points land on FILM's top-down map.

FILM's map frame: rows grow with -X and columns with +Y (FILM's x = THOR z, FILM's y = -THOR x), so
FILM's "o = 0 faces +column, o = 90 faces +row" holds on the arrays. ``row_origin`` is the X of the
top edge of row 0 and ``col_origin`` the Y of the left edge of column 0.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class MapGeometry:
    size: int = 240
    resolution: float = 0.05
    row_origin: float = 6.0
    col_origin: float = -6.0

    def cells(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, inside) of world points (N, 3)."""
        rows = np.floor((self.row_origin - points[:, 0]) / self.resolution).astype(np.int64)
        cols = np.floor((points[:, 1] - self.col_origin) / self.resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
        return rows, cols, inside

    def centre(self, row: float, col: float) -> tuple[float, float]:
        """World (X, Y) of a cell's centre."""
        return (self.row_origin - (row + 0.5) * self.resolution, self.col_origin + (col + 0.5) * self.resolution)

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "MapGeometry":
        try:
            return cls(int(d["size"]), float(d["resolution"]), float(d["row_origin"]), float(d["col_origin"]))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"map geometry: needs size, resolution, row_origin, col_origin ({err})") from None
