"""A detector plugin from the RGB frame alone: each configured label is the pixels whose chromaticity
(``rgb / rgb.sum()``, which shading does not change) lies within ``tolerance`` of its colour's."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from perception.base import Detections, Detector, check_rgb


class ColourKeyConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: Literal["colour_key"] = "colour_key"
    colours: dict[str, tuple[float, float, float]] = Field(
        default_factory=dict, description="label -> its colour, RGB in [0, 1]")
    tolerance: float = Field(0.02, gt=0, description="largest chromaticity distance of a pixel of the label")
    min_pixels: int = Field(20, ge=1, description="fewer matching pixels: no detection")


def chromaticity(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=np.float32)
    return rgb / np.maximum(rgb.sum(-1, keepdims=True), 1e-6)


class ColourKeyDetector(Detector):
    config_class = ColourKeyConfig

    def __init__(self, config: ColourKeyConfig | None = None):
        self.config = config or ColourKeyConfig()

    @classmethod
    def from_config(cls, config: ColourKeyConfig) -> "ColourKeyDetector":
        return cls(config)

    def __call__(self, rgb: np.ndarray, **_) -> Detections:
        check_rgb(rgb)
        chroma = chromaticity(rgb)
        dark = rgb.max(-1) < 20  # no colour to read in the shadows
        masks, labels, scores = [], [], []
        for label, colour in self.config.colours.items():
            dist = np.linalg.norm(chroma - chromaticity(np.array(colour)), axis=-1)
            mask = (dist < self.config.tolerance) & ~dark
            if mask.sum() >= self.config.min_pixels:
                masks.append(mask)
                labels.append(label)
                scores.append(float(1.0 - dist[mask].mean() / self.config.tolerance))
        h, w = rgb.shape[:2]
        stack = np.stack(masks) if masks else np.zeros((0, h, w), dtype=bool)
        return Detections(stack, labels, np.array(scores, dtype=np.float32))
