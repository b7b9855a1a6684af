"""Ground-truth perception from a recording's instance segmentation (FILM's GT setting)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from perception.base import Detections, Detector, check_rgb

STUFF = ("background", "floor", "wall", "furniture")


class ReplayDetectorConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: Literal["replay"] = "replay"
    ignore: list[str] = Field(list(STUFF), description="labels that are not objects (no detection)")
    min_pixels: int = Field(1, ge=1, description="smaller instances are dropped")


class ReplayDetector(Detector):
    """``seg`` holds instance ids per pixel and ``instance_labels`` maps each id to its class.

    Id 0 and ids whose label is in ``ignore`` (walls, floor) produce no detection. An id with no
    label is an error naming the id, since silently dropping it would hide a broken recording.
    """

    config_class = ReplayDetectorConfig

    def __init__(self, config: ReplayDetectorConfig | None = None):
        self.config = config or ReplayDetectorConfig()
        self.ignore = set(self.config.ignore)
        self.min_pixels = self.config.min_pixels

    @classmethod
    def from_config(cls, config: ReplayDetectorConfig) -> "ReplayDetector":
        return cls(config)

    def __call__(self, rgb: np.ndarray, seg: np.ndarray | None = None,
                 instance_labels: dict[int, str] | None = None, **_) -> Detections:
        check_rgb(rgb)
        if seg is None or instance_labels is None:
            raise ValueError("the replay detector needs the frame's 'seg' and 'instance_labels'")
        if seg.shape != rgb.shape[:2]:
            raise ValueError(f"seg shape {seg.shape} does not match the rgb frame {rgb.shape[:2]}")
        masks, labels = [], []
        for inst in np.unique(seg):
            inst = int(inst)
            if inst == 0:
                continue
            if inst not in instance_labels:
                raise ValueError(f"instance id {inst} in seg has no entry in instance_labels")
            label = instance_labels[inst]
            mask = seg == inst
            if label in self.ignore or mask.sum() < self.min_pixels:
                continue
            masks.append(mask)
            labels.append(label)
        h, w = seg.shape
        stack = np.stack(masks) if masks else np.zeros((0, h, w), dtype=bool)
        return Detections(stack, labels, np.ones(len(labels), dtype=np.float32))
