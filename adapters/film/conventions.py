"""FILM's conventions (docs/architecture.md): action ids, pose to cell, and the turn rule.

- 5 cm cells; ``pose_pred`` = [x_m, y_m, o_deg, gx1, gx2, gy1, gy2];
- start cell = [int(y*100/5 - gx1), int(x*100/5 - gy1)];
- o = 0 faces +column, o = 90 faces +row;
- a short-term goal more than 45 degrees off the heading is turned to first.
"""

from __future__ import annotations

import math
import re

import numpy as np
from scipy import ndimage

STOP, MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT = 0, 1, 2, 3
# FILM's own planner also answers 5 at a stop short of its goal: look down, look up, turn left
LOOK_DOWN_UP_LEFT = 5
ACTION_NAMES = {STOP: "Stop", MOVE_AHEAD: "MoveAhead", ROTATE_LEFT: "RotateLeft", ROTATE_RIGHT: "RotateRight",
                LOOK_DOWN_UP_LEFT: "LookDownUpLeft"}
RESOLUTION_CM = 5
TURN_ANGLE = 90.0


def pose_to_cell(pose_pred) -> tuple[tuple[int, int], float]:
    """The agent's cell in the local map and its heading in degrees, FILM's way."""
    x, y, o, gx1, _gx2, gy1, _gy2 = (float(v) for v in np.asarray(pose_pred).ravel()[:7])
    row = int(y * 100.0 / RESOLUTION_CM - gx1)
    col = int(x * 100.0 / RESOLUTION_CM - gy1)
    return (row, col), o % 360.0


def angle_to(start: tuple[int, int], cell: tuple[float, float]) -> float:
    """FILM's angle from the agent to a cell, degrees: 0 = +col, 90 = +row."""
    return math.degrees(math.atan2(cell[0] - start[0], cell[1] - start[1]))


def relative_angle(heading: float, start: tuple[int, int], cell: tuple[float, float]) -> float:
    """Heading minus the direction to ``cell``, in (-180, 180]."""
    rel = (heading - angle_to(start, cell)) % 360.0
    return rel - 360.0 if rel > 180.0 else rel


def turn_or_go(heading: float, start: tuple[int, int], cell: tuple[float, float]) -> int:
    """FILM's rule: right if the goal is over half a turn clockwise, left if counter-clockwise,
    else ahead. RotateRight lowers o (FILM's o is THOR's rotation negated)."""
    rel = relative_angle(heading, start, cell)
    if rel > TURN_ANGLE / 2.0:
        return ROTATE_RIGHT
    if rel < -TURN_ANGLE / 2.0:
        return ROTATE_LEFT
    return MOVE_AHEAD


def face_then_stop(goal: np.ndarray, cell: tuple[int, int], heading: float) -> int:
    """Turn towards the nearest goal object's centre, then stop. The centre, not the nearest cell:
    that one can sit on the other side of the 45 degree line."""
    parts, _ = ndimage.label(goal)
    gr, gc = np.nonzero(goal)
    k = int(np.argmin(np.hypot(gr - cell[0], gc - cell[1])))
    rows, cols = np.nonzero(parts == parts[gr[k], gc[k]])
    target = (float(rows.mean()), float(cols.mean()))
    if abs(relative_angle(heading, cell, target)) <= TURN_ANGLE / 2.0:
        return STOP
    action = turn_or_go(heading, cell, target)
    return STOP if action == MOVE_AHEAD else action


def face_heading(heading: float, target: float) -> int:
    """Turn towards heading ``target`` (degrees, FILM's o), the short way round; Stop once faced."""
    k = int(round((target - heading) / TURN_ANGLE)) % 4
    if k == 0:
        return STOP
    return ROTATE_RIGHT if k == 3 else ROTATE_LEFT  # RotateLeft raises o


def humanize(category: str) -> str:
    """FILM / THOR category names as words for the text encoder: 'AlarmClock' -> 'alarm clock'."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", category).lower()
