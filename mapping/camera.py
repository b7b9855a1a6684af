"""Pinhole intrinsics and the camera pose of an agent, in the world frame the mapper uses.

World frame: right-handed, Z up, floor at Z = 0. A replica of an ALFRED scene puts THOR's x on X
and THOR's z on Y, so a heading (``yaw``) keeps ALFRED's meaning: 0 faces +Y (THOR +z), 90 faces +X
(THOR +x), and a right turn adds 90. Camera frame: x right, y down, z forward (OpenCV, open3d).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float) -> "Intrinsics":
        """Square pixels; the principal point at the image centre (pixel centres at integers)."""
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan((self.height / 2.0) / self.fy))

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Intrinsics":
        try:
            return cls(int(d["width"]), int(d["height"]), float(d["fx"]), float(d["fy"]), float(d["cx"]), float(d["cy"]))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"camera intrinsics: needs width, height, fx, fy, cx, cy ({err})") from None


def camera_axes(yaw_deg: float, pitch_down_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World directions of the camera's right, down and forward axes."""
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_down_deg)
    forward = np.array([math.sin(yaw) * math.cos(pitch), math.cos(yaw) * math.cos(pitch), -math.sin(pitch)])
    right = np.array([math.cos(yaw), -math.sin(yaw), 0.0])  # forward x Z, normalised
    down = np.cross(forward, right)
    return right, down, forward


def camera_to_world(eye: tuple[float, float, float], yaw_deg: float, pitch_down_deg: float) -> np.ndarray:
    """4 x 4 transform of camera-frame points into the world frame."""
    right, down, forward = camera_axes(yaw_deg, pitch_down_deg)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = right, down, forward, eye
    return t
