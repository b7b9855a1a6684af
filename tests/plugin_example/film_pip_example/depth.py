"""A depth plugin: the sensor's depth with a 3 x 3 median filter, which removes speckle and fills
single invalid pixels from their neighbours (a pixel with no valid neighbour stays NaN)."""

from __future__ import annotations

import warnings
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class MedianDepthConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: Literal["median"] = "median"
    max_range: float = Field(10.0, gt=0, description="metres; farther returns are invalid")


class MedianDepth:
    config_class = MedianDepthConfig

    def __init__(self, config: MedianDepthConfig | None = None):
        self.config = config or MedianDepthConfig()

    @classmethod
    def from_config(cls, config: MedianDepthConfig) -> "MedianDepth":
        return cls(config)

    def __call__(self, rgb: np.ndarray, sensor: np.ndarray | None = None) -> np.ndarray:
        if sensor is None or sensor.ndim != 2:
            raise ValueError("median depth needs the (H, W) depth frame")
        depth = sensor.astype(np.float32)
        depth[~np.isfinite(depth) | (depth <= 0) | (depth > self.config.max_range)] = np.nan
        padded = np.pad(depth, 1, constant_values=np.nan)
        h, w = depth.shape
        windows = np.stack([padded[r:r + h, c:c + w] for r in range(3) for c in range(3)])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN window stays NaN
            return np.nanmedian(windows, axis=0).astype(np.float32)
