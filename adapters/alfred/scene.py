"""The map of one ALFRED trajectory: free space, objects, and what a pose can see.

Free = the floor plan's layout cells plus every cell the trajectory's expert occupies (the layout
alone misses about 7 % of expert moves). Objects come from ``scene.object_poses``, from the object
ids in the plan, and from the floor plan's receptacle ids (``Type|x|y|z``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import ndimage

from adapters.alfred.data import FloorPlan, ObjectId, Trajectory
from adapters.alfred.episodes import expert_poses
from adapters.film.geometry import STEP, MapFrame, Pose
from film_pip.grid import line_cells

WALL_HEIGHT = 2.5
FURNITURE_HEIGHT = 0.9
SMALL, LARGE, SLAB = 0.12, 0.3, 0.04  # the replica's objects: small cubes; receptacles: LARGE x LARGE x SLAB slabs
# objects that stand on the floor where the plan puts them (pivot under 0.3 m), with their height: the
# cell is floor, not furniture hiding them like a drawer's contents
STANDS_ON_FLOOR = {"FloorLamp": 1.5, "BasketBall": 0.24}
RECEPTACLES = {
    "ArmChair", "Bathtub", "BathtubBasin", "Bed", "Cabinet", "Cart", "CoffeeMachine", "CoffeeTable", "CounterTop",
    "Desk", "DiningTable", "Drawer", "Dresser", "Fridge", "GarbageCan", "LaundryHamper", "Microwave", "Ottoman",
    "Safe", "Shelf", "SideTable", "Sink", "SinkBasin", "Sofa", "StoveBurner", "TVStand", "Toilet", "Television",
}


@dataclass
class SceneMap:
    frame: MapFrame
    free: np.ndarray  # (S, S) bool, in the map frame
    objects: list[tuple[str, tuple[int, int]]] = field(default_factory=list)  # (type, cell)
    # (type, cell) -> the 5 cm pixel of the cell that holds the object's position (MapFrame.sub_cell)
    sub_cells: dict[tuple[str, tuple[int, int]], tuple[int, int]] = field(default_factory=dict)
    # (type, cell) -> the object's ALFRED position (x, y, z) in metres (y up): replica scenes use it
    positions: dict[tuple[str, tuple[int, int]], tuple[float, float, float]] = field(default_factory=dict)
    _surfaces: dict[int, "Surfaces"] = field(default_factory=dict, repr=False, compare=False)

    @property
    def size(self) -> int:
        return self.frame.size

    def is_free(self, pose: Pose) -> bool:
        cell = self.frame.cell(pose.ix, pose.iz)
        return self.frame.inside(cell) and bool(self.free[cell])

    def object_types(self) -> list[str]:
        return sorted({t for t, _ in self.objects})

    def surfaces(self, depth_cells: int = 4) -> "Surfaces":
        """What stands on each cell, as the replica builds it (see ``Surfaces``)."""
        if depth_cells not in self._surfaces:
            self._surfaces[depth_cells] = self._build_surfaces(depth_cells)
        return self._surfaces[depth_cells]

    def _build_surfaces(self, depth_cells: int) -> "Surfaces":
        free = self.free
        near_free = ndimage.binary_dilation(free, np.ones((2 * depth_cells + 1,) * 2, bool)) & ~free
        holds = np.zeros(free.shape, bool)  # cells with something standing on furniture (or in it)
        floor = np.zeros(free.shape, bool)  # cells with only a floor-standing object (a lamp)
        top = np.full(free.shape, FURNITURE_HEIGHT)
        for (kind, cell), (_, y, _) in self.positions.items():
            if kind in STANDS_ON_FLOOR and y < 0.3:
                floor[cell] = True
                continue
            holds[cell] = True
            if kind not in RECEPTACLES and 0.3 <= y <= 1.2:
                top[cell] = min(top[cell], max(y - SMALL / 2.0 - 0.01, 0.3))
        floor &= ~holds
        _, nearest_free = ndimage.distance_transform_edt(~free, return_indices=True)
        furniture = near_free & ~floor & (ndimage.binary_dilation(holds, np.ones((3, 3), bool))
                                          | _fronts(nearest_free, holds & near_free))
        # the lamp's cell and the clearance round it that ALFRED's grid keeps the agent out of
        floor = near_free & ~furniture & (ndimage.binary_dilation(floor, np.ones((5, 5), bool))
                                           | _fronts(nearest_free, floor & near_free))
        height = np.where(near_free & ~floor, np.where(furniture, top, WALL_HEIGHT), 0.0)
        tops = {}
        for (kind, cell), (_, y, _) in self.positions.items():
            centre = object_centre(kind, y, height[cell] if furniture[cell] else 0.0)
            tops[kind, cell] = centre + object_size(kind)[1] / 2.0
        return Surfaces(height, furniture, near_free, tops)


def object_size(kind: str) -> tuple[float, float]:
    """(width, height) in metres of the replica's primitive for an object type."""
    if kind in RECEPTACLES:
        return LARGE, SLAB
    return SMALL, STANDS_ON_FLOOR.get(kind, SMALL)


def object_centre(kind: str, y: float, surface: float) -> float:
    """The height (m) of the centre of the replica's primitive for an object at ALFRED height ``y``:
    a receptacle's slab lies on the ``surface`` under it (or at its own height, if higher), the
    others keep their height, above the floor."""
    _, tall = object_size(kind)
    return max(y, (surface if kind in RECEPTACLES else 0.0) + tall / 2.0)


def _fronts(nearest_free: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The cells on the line from each of ``cells`` to its nearest free cell (``nearest_free``: its
    (row, col), as ``distance_transform_edt`` returns them): the front of the counter an object stands
    on (ALFRED's reachable grid keeps the agent a cell or two off it)."""
    nr, nc = nearest_free
    out = np.zeros(cells.shape, bool)
    for r, c in zip(*np.nonzero(cells)):
        n = 2 * int(max(abs(nr[r, c] - r), abs(nc[r, c] - c))) + 2
        pr, pc, _ = line_cells((int(nr[r, c]), int(nc[r, c])), np.array([r]), np.array([c]), n)
        out[pr[0], pc[0]] = True
    return out


@dataclass
class Surfaces:
    """The height of what stands on each cell: the floor (0) on free cells; furniture on non-free
    cells within ``depth_cells`` of free space that hold an object, touch one, or lie between one
    and the free space nearest to it (a counter's front), its top just under the lowest small
    object standing on it between 0.3 and 1.2 m (what lies lower is inside a drawer or cabinet),
    else at counter height (0.9 m); the floor again on a cell that holds only a floor-standing
    object (``STANDS_ON_FLOOR``: a floor lamp) and round it; room-height walls (2.5 m) on the other non-free
    cells within ``depth_cells``. Deeper cells hold nothing: walls hide them, and behind furniture
    the replica shows bare floor there."""

    height: np.ndarray  # (S, S) metres
    furniture: np.ndarray  # (S, S) bool
    near_free: np.ndarray  # (S, S) bool
    object_tops: dict[tuple[str, tuple[int, int]], float]  # (type, cell) -> its top, metres

    @cached_property
    def objects_top(self) -> np.ndarray:
        """(S, S) metres: the top of the highest object on each cell, 0 where none."""
        out = np.zeros(self.height.shape)
        for (_, cell), top in self.object_tops.items():
            out[cell] = max(out[cell], top)
        return out


def _plan_object_ids(traj: Trajectory) -> list[ObjectId]:
    out = []
    for high in traj.high_pddl:
        action = high.get("planner_action", {}) if isinstance(high, dict) else {}
        for key in ("objectId", "receptacleObjectId"):
            raw = action.get(key)
            if isinstance(raw, str):
                try:
                    out.append(ObjectId.parse(raw))
                except ValueError:
                    pass
    return out


def build_scene(traj: Trajectory, plan: FloorPlan, size: int = 48) -> SceneMap:
    layout = np.round(plan.reachable / STEP).astype(int)
    visited = np.array([(p.ix, p.iz) for p in expert_poses(traj)], dtype=int)
    cells = np.concatenate([layout, visited]) if len(layout) else visited
    frame = MapFrame.around(cells, size)
    free = np.zeros((size, size), dtype=bool)
    for ix, iz in cells:
        cell = frame.cell(int(ix), int(iz))
        if frame.inside(cell):
            free[cell] = True
    found: dict[tuple[str, tuple[int, int]], tuple[float, float, float]] = {}  # the first of a (type, cell) wins
    positions = list(traj.object_poses)
    positions += [(oid.type, oid.x, oid.y, oid.z) for oid in _plan_object_ids(traj) + plan.object_ids()]
    for kind, x, y, z in positions:
        found.setdefault((kind, frame.cell_of(x, z)), (x, y, z))
    subs = {key: frame.sub_cell(x, z) for key, (x, _, z) in found.items()}
    return SceneMap(frame, free, list(found), subs, found)
