"""The map of one ALFRED trajectory: free space, objects, and what a pose can see.

Free = the floor plan's layout cells plus every cell the trajectory's expert occupies (the layout
alone misses about 7 % of expert moves). Objects come from ``scene.object_poses``, from the object
ids in the plan, and from the floor plan's receptacle ids (``Type|x|y|z``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adapters.alfred.data import FloorPlan, ObjectId, Trajectory
from adapters.alfred.episodes import expert_poses
from adapters.alfred.geometry import STEP, MapFrame, Pose


@dataclass
class SceneMap:
    frame: MapFrame
    free: np.ndarray  # (S, S) bool, in the map frame
    objects: list[tuple[str, tuple[int, int]]] = field(default_factory=list)  # (type, cell)
    # (type, cell) -> the 5 cm pixel of the cell that holds the object's position (MapFrame.sub_cell)
    sub_cells: dict[tuple[str, tuple[int, int]], tuple[int, int]] = field(default_factory=dict)
    # (type, cell) -> the object's ALFRED position (x, y, z) in metres (y up): replica scenes use it
    positions: dict[tuple[str, tuple[int, int]], tuple[float, float, float]] = field(default_factory=dict)

    @property
    def size(self) -> int:
        return self.frame.size

    def is_free(self, pose: Pose) -> bool:
        cell = self.frame.cell(pose.ix, pose.iz)
        return self.frame.inside(cell) and bool(self.free[cell])

    def object_types(self) -> list[str]:
        return sorted({t for t, _ in self.objects})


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
    n = int(np.ceil(reach * 2)) + 2
    t = np.linspace(0.0, 1.0, n)[None, :]
    pr = np.rint(cell[0] + (tr[:, None] - cell[0]) * t).astype(int)
    pc = np.rint(cell[1] + (tc[:, None] - cell[1]) * t).astype(int)
    between = ~(((pr == tr[:, None]) & (pc == tc[:, None])) | ((pr == cell[0]) & (pc == cell[1])))
    # count distinct cells, not samples: a ray samples each cell about twice
    fresh = np.ones_like(pr, bool)
    fresh[:, 1:] = (pr[:, 1:] != pr[:, :-1]) | (pc[:, 1:] != pc[:, :-1])
    crossed = ((~free[pr, pc]) & between & fresh).sum(1)
    visible = crossed <= int(round(see_into_m / STEP))
    seen = np.zeros_like(free)
    seen[tr[visible], tc[visible]] = True
    return seen
