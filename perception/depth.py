"""Depth sources. ``SensorDepth`` passes the sensor's metric depth through, with invalid pixels
(NaN, inf, zero or negative, beyond range) masked as NaN so they never become points."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from perception.base import DepthSource


class SensorDepthConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: Literal["sensor"] = "sensor"
    max_range: float = Field(10.0, gt=0, description="metres; farther returns are invalid")
    scale: float = Field(1.0, gt=0, description="metres per unit of the frame, e.g. 0.001 for uint16 millimetres")


class NoisyDepthConfig(SensorDepthConfig):
    type: Literal["noisy"] = "noisy"  # type: ignore[assignment]
    sigma: float = Field(0.02, ge=0, description="multiplicative Gaussian noise")
    dropout: float = Field(0.01, ge=0, le=1, description="share of pixels made invalid")
    seed: int = 0


class SensorDepth(DepthSource):
    config_class = SensorDepthConfig

    def __init__(self, max_range: float = 10.0, scale: float = 1.0):
        self.max_range = max_range
        self.scale = scale

    @classmethod
    def from_config(cls, config: SensorDepthConfig) -> "SensorDepth":
        return cls(config.max_range, config.scale)

    def __call__(self, rgb: np.ndarray, sensor: np.ndarray | None = None) -> np.ndarray:
        if sensor is None:
            raise ValueError("sensor depth needs the depth frame")
        if sensor.ndim != 2 or (rgb is not None and sensor.shape != rgb.shape[:2]):
            raise ValueError(f"depth frame: expected (H, W) matching rgb, got {sensor.shape}")
        if not np.issubdtype(sensor.dtype, np.number):
            raise ValueError(f"depth frame: expected a numeric dtype, got {sensor.dtype}")
        depth = sensor.astype(np.float32) * self.scale
        invalid = ~np.isfinite(depth) | (depth <= 0) | (depth > self.max_range)
        depth[invalid] = np.nan
        return depth


class NoisyDepth(DepthSource):
    """Wraps a depth source with multiplicative Gaussian noise and pixel dropout (robustness)."""

    config_class = NoisyDepthConfig

    @classmethod
    def from_config(cls, config: NoisyDepthConfig) -> "NoisyDepth":
        return cls(SensorDepth(config.max_range, config.scale), config.sigma, config.dropout, config.seed)

    def __init__(self, base: DepthSource, sigma: float = 0.02, dropout: float = 0.01, seed: int = 0):
        self.base, self.sigma, self.dropout = base, sigma, dropout
        self.rng = np.random.default_rng(seed)

    def __call__(self, rgb: np.ndarray, sensor: np.ndarray | None = None) -> np.ndarray:
        depth = self.base(rgb, sensor)
        noisy = depth * (1.0 + self.sigma * self.rng.standard_normal(depth.shape)).astype(np.float32)
        noisy[self.rng.random(depth.shape) < self.dropout] = np.nan
        return noisy
