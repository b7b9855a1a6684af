"""psi for the Kuka world: (pick, place, stack height) -> the IK waypoints of one pick-and-place.

Approach above the cube, descend, grasp, lift, carry at a safe height, descend onto the place,
release, retreat. Every waypoint lies over the workspace, and none drives the tool tip below the top
of a cube resting on the plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adapters.kuka.canvas import cell_of, footprint
from adapters.kuka.episodes import CUBE, X_RANGE, Y_RANGE
from adapters.kuka.sim import GRIP_GAP, KukaScene

SAFE_Z = 0.30  # tool tip height while travelling: above a four-cube tower
PLACE_CLEARANCE = 0.004  # the held cube is let go this far above its resting height
MARGIN = 0.05  # waypoints may lie this far outside the block workspace (a cube's width)
MIN_TIP_Z = CUBE + GRIP_GAP


@dataclass(frozen=True)
class Waypoint:
    name: str  # approach | descend | grasp | lift | carry | place | release | retreat
    xyz: tuple[float, float, float]


def clamp_xy(x: float, y: float) -> tuple[float, float]:
    return (min(max(x, X_RANGE[0] - MARGIN), X_RANGE[1] + MARGIN),
            min(max(y, Y_RANGE[0] - MARGIN), Y_RANGE[1] + MARGIN))


def pick_and_place(pick: tuple[float, float, float], place: tuple[float, float], height: int) -> list[Waypoint]:
    """Waypoints to move the cube centred at ``pick`` onto ``place`` at stack level ``height``
    (0 = on the plane, 1 = on one cube, ...)."""
    px, py = clamp_xy(pick[0], pick[1])
    qx, qy = clamp_xy(place[0], place[1])
    grip_z = max(pick[2] + CUBE / 2 + GRIP_GAP, MIN_TIP_Z)
    place_z = max((height + 1) * CUBE + GRIP_GAP + PLACE_CLEARANCE, MIN_TIP_Z)
    return [
        Waypoint("approach", (px, py, SAFE_Z)),
        Waypoint("descend", (px, py, grip_z)),
        Waypoint("grasp", (px, py, grip_z)),
        Waypoint("lift", (px, py, SAFE_Z)),
        Waypoint("carry", (qx, qy, SAFE_Z)),
        Waypoint("place", (qx, qy, place_z)),
        Waypoint("release", (qx, qy, place_z)),
        Waypoint("retreat", (qx, qy, SAFE_Z)),
    ]


def execute(scene: KukaScene, block: str, waypoints: list[Waypoint]) -> None:
    """Run the waypoints in the scene, gripping ``block`` at ``grasp``."""
    for w in waypoints:
        if w.name == "grasp":
            scene.grip(block)
        elif w.name == "release":
            scene.release()
        else:
            scene.move_ee(w.xyz)


def top_cubes(blocks: dict[str, tuple[float, float, float]]) -> list[str]:
    """Cubes with nothing on them: the only ones a pick can take."""
    return [n for n, (x, y, z) in blocks.items()
            if not any(m != n and abs(z2 - z - CUBE) < CUBE / 2 and math.hypot(x2 - x, y2 - y) < CUBE / 2
                       for m, (x2, y2, z2) in blocks.items())]


def read_plan(path_map: np.ndarray, goal_map: np.ndarray | None,
              blocks: dict[str, tuple[float, float, float]]) -> tuple[str, tuple[int, int]]:
    """(cube to pick, canvas cell to place it on) from a painted plan. The place is the top cube
    under the most goal paint (its cell), or, where no cube is painted, the top-left cell of the 2 x 2
    free cells under the most paint (the cube goes on the plane there). The pick is the other top
    cube under the most path paint."""
    tops = top_cubes(blocks)
    target = goal_map if goal_map is not None else path_map

    def score(m: np.ndarray, n: str) -> float:  # a cube pushed off the canvas has no cells: no paint
        cells = footprint(*blocks[n][:2])
        return float(np.mean([m[c] for c in cells])) if cells else 0.0

    ranked = sorted(tops, key=lambda n: score(target, n), reverse=True)
    if goal_map is None:  # without a goal channel: the two most painted cubes, the more painted picked
        ranked = ranked[1:] + ranked[:1]
    place = ranked[0] if len(ranked) > 1 and score(target, ranked[0]) >= 0.25 else None
    pick = max((n for n in tops if n != place), key=lambda n: score(path_map, n))
    if place is not None:
        return pick, cell_of(*blocks[place][:2])
    free = target.astype(np.float64)
    for n in blocks:
        for c in footprint(*blocks[n][:2]):
            free[c] = -np.inf
    windows = free[:-1, :-1] + free[1:, :-1] + free[:-1, 1:] + free[1:, 1:]  # a cube covers 2 x 2 cells
    return pick, tuple(int(v) for v in np.unravel_index(int(np.argmax(windows)), windows.shape))
