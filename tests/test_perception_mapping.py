import numpy as np
import pytest

from film_pip import registry
from mapping import Intrinsics, MapGeometry, camera_to_world, depth_to_points, pool_points
from mapping.camera import camera_axes
from perception.depth import NoisyDepth, SensorDepth
from perception.replay import ReplayDetector


def test_backprojection_matches_a_hand_computed_point():
    # a level camera 1.5 m up at the origin, facing +Y: camera x = +X, y (down) = -Z, z = +Y
    k = Intrinsics(width=6, height=4, fx=3.0, fy=3.0, cx=2.5, cy=1.5)
    depth = np.full((4, 6), np.nan, dtype=np.float32)
    depth[1, 5] = 2.0
    points, pixels = depth_to_points(depth, k, camera_to_world((0.0, 0.0, 1.5), 0.0, 0.0))
    x_cam, y_cam = (5 - 2.5) * 2.0 / 3.0, (1 - 1.5) * 2.0 / 3.0
    np.testing.assert_allclose(points, [[x_cam, 2.0, 1.5 - y_cam]], atol=1e-6)
    assert pixels.tolist() == [1 * 6 + 5]


def test_invalid_depth_is_masked_never_a_point():
    raw = np.array([[1.0, np.nan, np.inf], [0.0, -1.0, 50.0]], dtype=np.float32)
    depth = SensorDepth(max_range=10.0)(np.zeros((2, 3, 3), np.uint8), raw)
    assert np.isfinite(depth).sum() == 1 and depth[0, 0] == 1.0
    k = Intrinsics(3, 2, 1.0, 1.0, 1.0, 0.5)
    points, pixels = depth_to_points(raw, k, np.eye(4), max_range=10.0)  # raw: the mapper masks too
    assert pixels.tolist() == [0] and np.isfinite(points).all()


def test_pose_transforms_follow_film_conventions():
    # ALFRED rotation 90 faces THOR +x = world +X; FILM's map rows grow with -X, so ahead = up
    right, down, forward = camera_axes(90.0, 45.0)
    np.testing.assert_allclose(forward, [np.sqrt(0.5), 0.0, -np.sqrt(0.5)], atol=1e-9)
    np.testing.assert_allclose(right, [0.0, -1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(down, np.cross(forward, right))
    g = MapGeometry(size=240, resolution=0.05, row_origin=6.0, col_origin=-6.0)
    rows, cols, inside = g.cells(np.array([[0.01, 0.01, 0.0], [1.01, 0.01, 0.0], [0.01, 1.01, 0.0]]))
    assert inside.all() and rows[1] == rows[0] - 20 and cols[2] == cols[0] + 20
    assert g.centre(rows[0], cols[0]) == pytest.approx((0.025, 0.025))


def test_depth_frame_of_wrong_shape_is_a_clear_error():
    with pytest.raises(ValueError, match="depth frame"):
        SensorDepth()(np.zeros((2, 3, 3), np.uint8), np.zeros((3, 3)))


def test_noisy_depth_keeps_invalid_pixels_invalid():
    raw = np.array([[1.0, np.nan]], dtype=np.float32)
    d = NoisyDepth(SensorDepth(), sigma=0.1, dropout=0.0)(np.zeros((1, 2, 3), np.uint8), raw)
    assert np.isnan(d[0, 1]) and d[0, 0] != 1.0


def test_height_pooling_bands_obstacles_and_labels():
    g = MapGeometry(size=2, resolution=0.5, row_origin=1.0, col_origin=0.0)
    # (X, Y, Z): row 0 holds X in (0.5, 1], column 0 holds Y in [0, 0.5)
    pts = np.array([[0.9, 0.1, 0.5], [0.9, 0.1, 2.5], [0.1, 0.6, 0.05], [0.9, 0.6, 0.9], [0.1, 0.1, 3.0]])
    grid = pool_points(pts, np.array([0, -1, -1, 1, -1]), g, n_labels=2, band=(0.2, 1.5))
    assert grid.explored.all()
    assert grid.obstacle.tolist() == [[True, True], [False, False]]  # floor point and ceiling point: not obstacles
    assert grid.semantic[0].tolist() == [[True, False], [False, False]]
    assert grid.semantic[1].tolist() == [[False, True], [False, False]]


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
