"""psi for the Kuka world: (pick, place, stack height) -> the IK waypoints of one pick-and-place.

Approach above the cube, descend, grasp, lift, carry at a safe height, descend onto the place,
release, retreat. Every waypoint lies over the workspace, and none drives the tool tip below the top
of a cube resting on the plane.
"""

from __future__ import annotations

from dataclasses import dataclass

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
