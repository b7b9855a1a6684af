"""A pybullet replica of an ALFRED floor plan (docs/formats.md), rendered by FILM's camera.

- Floor: a slab with its top at Z = 0 (THOR's floor, y = 0).
- Cells that are not free: boxes, up to ``depth_cells`` (4) from free space, as
  ``SceneMap.surfaces`` lays them out (the map level's camera view reads the same layout). A
  non-free cell that holds an object (or touches one, or lies between one and free space) is
  furniture, counter height or lower so that the objects on it show; one that holds only a floor
  lamp is floor; the others are room-height walls. Deeper cells get no box: walls
  hide them, and over furniture the camera sees bare floor there. ALFRED's reachable grid keeps
  the agent's radius off the furniture, so a counter's front objects often lie three or four cells
  from free space.
- Objects: labelled, coloured cubes at their ALFRED positions and heights; receptacles (counters,
  tables, sinks, ...) are larger, flat slabs; floor lamps are 1.5 m poles (``object_size``).

World frame (``mapping.camera``): X = THOR x, Y = THOR z, Z up. Instance ids of the segmentation:
0 nothing, 1 floor, 2 wall, 3 furniture, 10 + k the k-th object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from adapters.film.geometry import STEP, MapFrame, Pose
from adapters.alfred.scene import SceneMap, object_centre, object_size
from adapters.pybullet_client import PybulletClient
from adapters.replica.palette import STUFF_COLOURS, replica_colour
from mapping.camera import Intrinsics, camera_to_world
from mapping.frame import MapGeometry

INSET = 0.01  # box faces that look onto free space stay 1 cm inside their cell
STUFF = {1: "floor", 2: "wall", 3: "furniture"}
FIRST_OBJECT = 10


@dataclass(frozen=True)
class FilmCamera:
    """FILM's camera: 300 x 300, 60 degrees horizontal FOV, 1.55 m high, 45 degrees down."""

    width: int = 300
    height: int = 300
    hfov_deg: float = 60.0
    height_m: float = 1.55
    horizon_deg: float = 45.0
    near: float = 0.05
    far: float = 20.0

    @property
    def intrinsics(self) -> Intrinsics:
        return Intrinsics.from_fov(self.width, self.height, self.hfov_deg)

    def pose(self, pose: Pose) -> np.ndarray:
        """Camera-to-world transform at an ALFRED grid pose."""
        return camera_to_world((pose.x, pose.z, self.height_m), pose.rotation, self.horizon_deg)


def film_geometry(frame: MapFrame, fine: int = 5) -> MapGeometry:
    """FILM's 5 cm map over a 48 x 48 canvas of 25 cm cells: cell (r, c) covers pixels [5r, 5r + 5)."""
    return MapGeometry(frame.size * fine, STEP / fine, (frame.r0 + 0.5) * STEP, (frame.c0 - 0.5) * STEP)


@dataclass
class Box:
    centre: tuple[float, float, float]
    half: tuple[float, float, float]
    instance: int


class ReplicaScene(PybulletClient):
    def __init__(self, scene: SceneMap, camera: FilmCamera | None = None, depth_cells: int = 4):
        self.scene, self.camera = scene, camera or FilmCamera()
        self.geometry = film_geometry(scene.frame)
        self.instance_labels: dict[int, str] = dict(STUFF)
        self.object_keys: dict[int, tuple[str, tuple[int, int]]] = {}  # instance -> the SceneMap's (type, cell)
        self.boxes: list[Box] = []
        self._layout(depth_cells)
        super().__init__()
        self._body_instance: dict[int, int] = {}
        self._build()

    # -- layout ------------------------------------------------------------------------------
    def _cell_xy(self, r: int, c: int) -> tuple[float, float]:
        f = self.scene.frame
        return (f.r0 - r) * STEP, (f.c0 + c) * STEP

    def _layout(self, depth_cells: int) -> None:
        free = self.scene.free
        size = free.shape[0]
        surfaces = self.scene.surfaces(depth_cells)
        furniture, top = surfaces.furniture, surfaces.height
        objects = sorted(self.scene.positions.items())
        for r, c in zip(*np.nonzero(surfaces.near_free & (top > 0))):  # a lamp's cell is floor
            height = float(top[r, c])
            x, y = self._cell_xy(r, c)
            # inset the faces that look onto free space (rows grow with -X, columns with +Y)
            inset = [INSET if 0 <= r + dr < size and 0 <= c + dc < size and free[r + dr, c + dc] else 0.0
                     for dr, dc in ((-1, 0), (1, 0), (0, 1), (0, -1))]
            x_hi, x_lo, y_hi, y_lo = (STEP / 2 - i for i in inset)
            self.boxes.append(Box((x + (x_hi - x_lo) / 2, y + (y_hi - y_lo) / 2, height / 2),
                                  ((x_hi + x_lo) / 2, (y_hi + y_lo) / 2, height / 2), 3 if furniture[r, c] else 2))
        for k, ((kind, cell), (x, y, z)) in enumerate(objects):
            inst = FIRST_OBJECT + k
            self.instance_labels[inst] = kind
            self.object_keys[inst] = (kind, cell)
            width, tall = object_size(kind)
            zc = object_centre(kind, y, float(top[cell]) if furniture[cell] else 0.0)
            self.boxes.append(Box((x, z, zc), (width / 2.0, width / 2.0, tall / 2.0), inst))

    def _build(self) -> None:
        cid = self.client
        extent = self.scene.size * STEP
        centre = self._cell_xy(self.scene.size // 2, self.scene.size // 2)
        floor = Box((centre[0], centre[1], -0.05), (extent, extent, 0.05), 1)
        for box in [floor] + self.boxes:
            colour = STUFF_COLOURS.get(box.instance) or replica_colour(self.instance_labels[box.instance])
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=box.half, rgbaColor=[*colour, 1.0], physicsClientId=cid)
            body = p.createMultiBody(baseMass=0, baseVisualShapeIndex=vis, basePosition=box.centre, physicsClientId=cid)
            self._body_instance[body] = box.instance
        lut = np.zeros(max(self._body_instance) + 2, np.uint16)
        for body, inst in self._body_instance.items():
            lut[body] = inst
        self._lut = lut

    # -- rendering ---------------------------------------------------------------------------
    def render(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8, metric depth (H, W) float32 (NaN where nothing was hit) and
        instance ids (H, W) uint16 at a grid pose."""
        cam = self.camera
        t = cam.pose(pose)
        eye, down, forward = t[:3, 3], t[:3, 1], t[:3, 2]
        view = p.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), (-down).tolist(), physicsClientId=self.client)
        proj = p.computeProjectionMatrixFOV(fov=cam.intrinsics.vfov_deg, aspect=cam.width / cam.height,
                                            nearVal=cam.near, farVal=cam.far, physicsClientId=self.client)
        _, _, rgba, zbuf, seg = p.getCameraImage(cam.width, cam.height, view, proj, shadow=0,
                                                 lightDirection=[0.4, -0.3, 1.0], renderer=p.ER_TINY_RENDERER,
                                                 physicsClientId=self.client)
        rgb = np.asarray(rgba, np.uint8).reshape(cam.height, cam.width, 4)[..., :3].copy()
        zbuf = np.asarray(zbuf, np.float64).reshape(cam.height, cam.width)
        depth = (cam.far * cam.near / (cam.far - (cam.far - cam.near) * zbuf)).astype(np.float32)
        seg = np.asarray(seg, np.int64).reshape(cam.height, cam.width)
        ids = np.where(seg >= 0, self._lut[np.clip(seg, 0, len(self._lut) - 1)], 0).astype(np.uint16)
        depth[ids == 0] = np.nan
        return rgb, depth, ids

    # -- ground truth ------------------------------------------------------------------------
    def camera_sees(self, pose: Pose, min_pixels: int = 20, max_range: float = 5.0
                    ) -> tuple[np.ndarray, set[tuple[str, tuple[int, int]]]]:
        """What the camera sees at a pose, on the 25 cm canvas: the cells its depth points (up to
        ``max_range`` of depth) fall in, and the objects (type, cell) with ``min_pixels`` in the frame.
        The map level's ``CameraView`` is measured against it (``benchmarks/visibility_check.py``)."""
        from mapping.pointcloud import depth_to_points

        _, depth, ids = self.render(pose)
        points, _ = depth_to_points(depth, self.camera.intrinsics, self.camera.pose(pose), max_range=max_range)
        rows, cols, inside = self.geometry.cells(points)  # FILM's 5 cm map; a canvas cell is 5 x 5 of it
        fine = self.geometry.size // self.scene.size
        cells = np.zeros((self.scene.size,) * 2, bool)
        cells[rows[inside] // fine, cols[inside] // fine] = True
        inst, counts = np.unique(ids[ids >= FIRST_OBJECT], return_counts=True)
        return cells, {self.object_keys[int(i)] for i, n in zip(inst, counts) if n >= min_pixels}

    def true_map(self, band: tuple[float, float] = (0.15, 1.8)) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The replica's top-down truth on FILM's 5 cm map: obstacles (any box that reaches into
        the height band) and, per object class, the cells where it is the topmost surface, as a
        camera straight above would see it (what lies inside furniture is not on the map)."""
        g = self.geometry
        px, py = g.centre(*np.mgrid[0:g.size, 0:g.size])
        reach = g.resolution / 2 - 1e-6  # a cell is covered where the box overlaps it at all, as a map marks it
        obstacle = np.zeros((g.size, g.size), bool)
        topmost = np.zeros((g.size, g.size), np.int64)
        for box in sorted(self.boxes, key=lambda b: b.centre[2] + b.half[2]):
            (x, y, z), (hx, hy, hz) = box.centre, box.half
            inside = (np.abs(px - x) < hx + reach) & (np.abs(py - y) < hy + reach)
            if z - hz <= band[1] and z + hz >= band[0]:
                obstacle |= inside
            topmost[inside] = box.instance
        classes: dict[str, np.ndarray] = {}
        for inst in np.unique(topmost[topmost >= FIRST_OBJECT]):
            kind = self.instance_labels[int(inst)]
            classes[kind] = classes.get(kind, np.zeros_like(obstacle)) | (topmost == inst)
        return obstacle, classes
