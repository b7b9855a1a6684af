import numpy as np
import pytest

from film_pip import registry
from mapping import backproject, pool_points
from perception.depth import NoisyDepth, SensorDepth
from perception.replay import ReplayDetector


def test_backprojection_matches_a_hand_computed_point():
    depth = np.full((4, 6), np.nan, dtype=np.float32)
    depth[1, 5] = 2.0
    pts = backproject(depth, fx=3.0, fy=3.0, cx=2.5, cy=1.5)
    np.testing.assert_allclose(pts, [[(5 - 2.5) * 2.0 / 3.0, (1 - 1.5) * 2.0 / 3.0, 2.0]])


def test_invalid_depth_is_masked_never_a_point():
    raw = np.array([[1.0, np.nan, np.inf], [0.0, -1.0, 50.0]], dtype=np.float32)
    depth = SensorDepth(max_range=10.0)(np.zeros((2, 3, 3), np.uint8), raw)
    assert np.isfinite(depth).sum() == 1 and depth[0, 0] == 1.0
    assert backproject(depth, 1, 1, 1, 1).shape == (1, 3)


def test_depth_frame_of_wrong_shape_is_a_clear_error():
    with pytest.raises(ValueError, match="depth frame"):
        SensorDepth()(np.zeros((2, 3, 3), np.uint8), np.zeros((3, 3)))


def test_noisy_depth_keeps_invalid_pixels_invalid():
    raw = np.array([[1.0, np.nan]], dtype=np.float32)
    d = NoisyDepth(SensorDepth(), sigma=0.1, dropout=0.0)(np.zeros((1, 2, 3), np.uint8), raw)
    assert np.isnan(d[0, 1]) and d[0, 0] != 1.0


def test_pooling_bands_obstacles_and_labels():
    pts = np.array([[0.1, 0.5, 0.1], [0.1, 2.5, 0.1], [0.6, 0.05, 0.6], [0.6, 0.9, 0.1]])
    grid = pool_points(pts, ["chair", None, None, "apple"], (2, 2), cell=0.5, origin=(0.0, 0.0), band=(0.2, 1.5))
    assert grid.explored.sum() == 3
    assert grid.obstacle[0, 0] and grid.obstacle[0, 1] and not grid.obstacle[1, 1]
    assert grid.semantic["chair"][0, 0] and grid.semantic["apple"][0, 1]


def test_replay_detector_masks_and_unknown_ids():
    seg = np.array([[0, 1, 1], [2, 2, 3]], dtype=np.uint16)
    rgb = np.zeros((2, 3, 3), np.uint8)
    det = ReplayDetector()(rgb, seg=seg, instance_labels={1: "Apple", 2: "floor", 3: "Mug"})
    assert det.labels == ["Apple", "Mug"] and det.masks.sum() == 3
    with pytest.raises(ValueError, match="instance id 3"):
        ReplayDetector()(rgb, seg=seg, instance_labels={1: "Apple", 2: "floor"})
    with pytest.raises(ValueError, match="rgb frame"):
        ReplayDetector()(rgb.astype(np.float32), seg=seg, instance_labels={})


def test_registries_discover_builtins_from_entry_points():
    assert {"pip", "fmm", "oracle"} <= set(registry.planners.names())
    assert {"minilm", "clip", "onehot"} <= set(registry.text_encoders.names())
    assert "compile" in registry.worlds.names()
    assert registry.detectors.get("replay") is ReplayDetector
    assert registry.depth_sources.get("sensor") is SensorDepth


def test_a_plugin_registers_and_validates_its_config():
    from typing import Literal

    from film_pip.config import TypedConfig, load_config
    from film_pip.planners.oracle import OraclePlanner

    class MyConfig(TypedConfig):
        type: Literal["mine"] = "mine"
        depth: int = 3

    class Mine(OraclePlanner):
        config_class = MyConfig

    registry.planners.register("mine", Mine)
    raw = {"world": {"type": "compile"}, "planner": {"type": "mine", "depth": 5}}
    assert load_config(raw=raw).planner.depth == 5
    with pytest.raises(Exception, match="planner.width: unknown key"):
        load_config(raw={"world": {"type": "compile"}, "planner": {"type": "mine", "width": 5}})
