"""What a pose sees at map level: FILM's camera over what stands on each cell (``CameraView``, the
default), or a flat ray test (``RayView``). Both answer ``look(scene, cell, film_o) -> (cells,
objects)``; ``benchmarks/visibility_check.py`` scores them against the replica's rendered frames."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adapters.film.geometry import STEP
from adapters.alfred.scene import SceneMap, Surfaces, object_size
from film_pip.grid import line_cells
from mapping.camera import camera_axes


def _lines(cell: tuple[int, int], tr: np.ndarray, tc: np.ndarray, n: int
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cells (rows, cols) that n samples of the line from ``cell`` to each (fractional) target
    fall in, whether a sample lies between the two cells (in neither), and the samples' fractions."""
    pr, pc, t = line_cells(cell, tr, tc, n)
    r, c = tr[:, None], tc[:, None]
    between = ~(((pr == np.rint(r)) & (pc == np.rint(c))) | ((pr == cell[0]) & (pc == cell[1])))
    return pr, pc, between, t


def visible_cells(free: np.ndarray, cell: tuple[int, int], film_o: float, fov_deg: float = 60.0,
                  range_m: float = 5.0, see_into_m: float = 1.0) -> np.ndarray:
    """Cells seen from ``cell`` facing ``film_o`` (FILM degrees): inside the horizontal field of view
    and the range, and not occluded.

    Non-free space occludes only once a ray has crossed more than ``see_into_m`` of it. The camera
    stands above counters, tables and sinks (a sink's centre lies half a metre into its counter,
    and no free cell is nearer), so the first metre of furniture is seen; deeper non-free space
    (walls, the rest of the house) hides what lies beyond. ``see_into_m=0`` makes every non-free
    cell a wall: the blocking cell itself is seen, nothing behind it."""
    size = free.shape[0]
    reach = range_m / STEP
    rows, cols = np.mgrid[0:size, 0:size]
    dr, dc = rows - cell[0], cols - cell[1]
    dist = np.hypot(dr, dc)
    angle = np.degrees(np.arctan2(dr, dc))  # FILM: 0 = +col, 90 = +row
    off = np.abs((angle - film_o + 180.0) % 360.0 - 180.0)
    cand = (dist <= reach) & ((off <= fov_deg / 2.0) | (dist < 1.0))
    tr, tc = np.nonzero(cand)
    pr, pc, between, _ = _lines(cell, tr, tc, int(np.ceil(reach * 2)) + 2)
    # count distinct cells, not samples: a ray samples each cell about twice
    fresh = np.ones_like(pr, bool)
    fresh[:, 1:] = (pr[:, 1:] != pr[:, :-1]) | (pc[:, 1:] != pc[:, :-1])
    crossed = ((~free[pr, pc]) & between & fresh).sum(1)
    visible = crossed <= int(round(see_into_m / STEP))
    seen = np.zeros_like(free)
    seen[tr[visible], tc[visible]] = True
    return seen


ObjectKey = tuple[str, tuple[int, int]]


@dataclass(frozen=True)
class RayView:
    """A flat ray test (``visible_cells``): the objects of every visible cell are seen."""

    fov_deg: float = 60.0
    range_m: float = 5.0
    see_into_m: float = 1.0

    def look(self, scene: SceneMap, cell: tuple[int, int], film_o: float) -> tuple[np.ndarray, set[ObjectKey]]:
        seen = visible_cells(scene.free, cell, film_o, self.fov_deg, self.range_m, self.see_into_m)
        return seen, {(t, c) for t, c in scene.objects if seen[c]}


@dataclass(frozen=True)
class CameraView:
    """The map level's stand-in for FILM's camera (the replica's ``FilmCamera``): a square image
    ``hfov_deg`` wide, ``eye_m`` above the floor, tilted ``pitch_deg`` down, depth up to ``range_m``
    along its optical axis."""

    hfov_deg: float = 60.0
    range_m: float = 5.0
    eye_m: float = 1.55
    pitch_deg: float = 45.0
    level_m: float = 0.25  # a cell's face is tried at its foot, every level_m up, and at its top

    def look(self, scene: SceneMap, cell: tuple[int, int], film_o: float) -> tuple[np.ndarray, set[ObjectKey]]:
        surfaces = scene.surfaces()
        return self.visible_cells(surfaces, cell, film_o), self.visible_objects(scene, surfaces, cell, film_o)

    def sees(self, height: np.ndarray, cell: tuple[int, int], film_o: float, tr: np.ndarray, tc: np.ndarray,
             z: np.ndarray) -> np.ndarray:
        """For points at (fractional) cells (tr, tc), z metres up: inside the image, within range,
        and no cell on the way (other than the camera's and the point's own) standing above the line
        of sight."""
        right, down, forward = camera_axes((-film_o) % 360.0, self.pitch_deg)
        # map rows grow with -X and columns with +Y (mapping.frame)
        offset = np.stack([-(tr - cell[0]) * STEP, (tc - cell[1]) * STEP, z - self.eye_m], axis=1)
        depth = offset @ forward
        tan_half = np.tan(np.radians(self.hfov_deg / 2.0))
        ok = (depth > 1e-6) & (depth <= self.range_m)
        ok &= (np.abs(offset @ right) <= tan_half * depth) & (np.abs(offset @ down) <= tan_half * depth)
        idx = np.flatnonzero(ok)
        pr, pc, between, t = _lines(cell, tr[idx], tc[idx], int(np.ceil(3 * self.range_m / STEP)) + 2)
        sight = self.eye_m + (z[idx][:, None] - self.eye_m) * t
        ok[idx] = ~((height[pr, pc] > sight + 1e-6) & between).any(1)
        return ok

    def visible_cells(self, surfaces: Surfaces, cell: tuple[int, int], film_o: float) -> np.ndarray:
        """Cells of which the camera sees some part: the floor, a face of what stands there, or the
        objects on it, tried at the cell's centre and near its corners. Counters hide the floor just
        behind them, not the room beyond; walls hide everything behind them."""
        height = surfaces.height
        rows, cols = np.mgrid[0:height.shape[0], 0:height.shape[1]]
        near = np.hypot(rows - cell[0], cols - cell[1]) <= 1.5 * self.range_m / STEP
        tr, tc = np.nonzero(near)
        tops = np.maximum(height, surfaces.objects_top)[tr, tc]
        levels = np.arange(0.0, tops.max() + 1e-6, self.level_m)
        lr, lc = np.repeat(tr, len(levels)), np.repeat(tc, len(levels))
        z = np.tile(levels, len(tr))
        below = z < np.repeat(tops, len(levels)) - 1e-6
        tr, tc, z = np.concatenate([lr[below], tr]), np.concatenate([lc[below], tc]), np.concatenate([z[below], tops])
        ok = self._any_corner(height, cell, film_o, tr, tc, z, np.full(len(z), 0.35))
        seen = np.zeros(height.shape, bool)
        seen[tr[ok], tc[ok]] = True
        return seen

    def visible_objects(self, scene: SceneMap, surfaces: Surfaces, cell: tuple[int, int], film_o: float
                        ) -> set[ObjectKey]:
        """The objects (type, cell) of which the camera sees the top, the middle or the foot, at the
        centre or a corner, at their own position. One whose top lies inside what stands on its cell
        (a drawer's contents) is never seen."""
        keys = [k for k, top in surfaces.object_tops.items() if top > surfaces.height[k[1]] + 1e-6]
        if not keys:
            return set()
        f = scene.frame
        tr = np.tile([f.r0 - scene.positions[k][0] / STEP for k in keys], 3)  # top, middle, foot
        tc = np.tile([scene.positions[k][2] / STEP - f.c0 for k in keys], 3)
        tops = np.array([surfaces.object_tops[k] for k in keys])
        sizes = np.array([object_size(k[0]) for k in keys])
        feet = np.maximum(tops - sizes[:, 1], surfaces.height[tuple(np.array([k[1] for k in keys]).T)])
        ok = self._any_corner(surfaces.height, cell, film_o, tr, tc, np.concatenate([tops, (tops + feet) / 2.0, feet]),
                              np.tile(0.9 * sizes[:, 0] / 2.0 / STEP, 3))
        return {key for key, hit in zip(keys, ok.reshape(3, len(keys)).any(0)) if hit}

    def _any_corner(self, height: np.ndarray, cell: tuple[int, int], film_o: float, tr: np.ndarray, tc: np.ndarray,
                    z: np.ndarray, half: np.ndarray) -> np.ndarray:
        """``sees`` at each point or at one of the four corners ``half`` cells from it."""
        signs = np.array([(0, 0), (-1, -1), (-1, 1), (1, -1), (1, 1)], float)
        r = (tr[None, :] + signs[:, :1] * half[None, :]).ravel()
        c = (tc[None, :] + signs[:, 1:] * half[None, :]).ravel()
        return self.sees(height, cell, film_o, r, c, np.tile(z, len(signs))).reshape(len(signs), -1).any(0)


def view_of(c, training: bool = False) -> CameraView | RayView:
    """The view an ALFRED world config asks for (``visibility``, or ``train_visibility`` for training
    canvases), with its field of view, range and camera pose."""
    if (c.train_visibility if training else c.visibility) == "camera":
        return CameraView(c.fov_degrees, c.view_range_m, c.camera_height_m, c.camera_pitch_deg)
    return RayView(c.fov_degrees, c.view_range_m, c.see_into_m)
