"""Interfaces of the perception stage."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass
class Detections:
    masks: np.ndarray  # (N, H, W) bool
    labels: list[str]
    scores: np.ndarray  # (N,) float in [0, 1]

    def __post_init__(self) -> None:
        if self.masks.ndim != 3 or len(self.labels) != self.masks.shape[0] != self.scores.shape[0]:
            raise ValueError("Detections: masks (N, H, W), labels (N) and scores (N) must agree")


class Detector(ABC):
    """``Detector(rgb, **frame) -> Detections``. ``frame`` carries what a recording or simulator has
    beside the image (``seg``, ``instance_labels``); a learned detector ignores it.

    A registered detector has a pydantic ``config_class`` (with its ``type``) and ``from_config``.
    """

    @abstractmethod
    def __call__(self, rgb: np.ndarray, **frame) -> Detections: ...


class DepthSource(ABC):
    """``DepthSource(rgb, sensor) -> depth``; registered like a detector."""

    @abstractmethod
    def __call__(self, rgb: np.ndarray, sensor: np.ndarray | None = None) -> np.ndarray:
        """(H, W) float32 metres; invalid pixels are NaN."""


def check_rgb(rgb: np.ndarray) -> np.ndarray:
    if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb frame: expected (H, W, 3) uint8, got {getattr(rgb, 'shape', None)} "
                         f"{getattr(rgb, 'dtype', type(rgb).__name__)}")
    return rgb
