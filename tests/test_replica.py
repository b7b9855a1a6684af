"""The egocentric pipeline: real pybullet replica scenes, the shipped recordings, and their replay
through perception -> mapping (open3d) -> the FILM planner slot."""

import json
import shutil
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from click.testing import CliRunner

from adapters.alfred.episodes import AlfredEpisode
from adapters.film.geometry import MapFrame, Pose
from adapters.alfred.scene import SceneMap
from adapters.replica.record import record_episode
from adapters.replica.recording import Recording, RecordingError
from adapters.replica.scene import FIRST_OBJECT, ReplicaScene
from adapters.replica.world import ReplicaWorld, ReplicaWorldConfig
from film_pip import registry
from film_pip.config import ConfigError, load_config
from film_pip.planners import build_planner
from mapping import depth_to_points

RECORDINGS = Path(__file__).parent / "data" / "recordings"
GOLDEN = json.loads((RECORDINGS / "golden.json").read_text())
CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def small_scene() -> SceneMap:
    """A 4 x 6 room (cells of 25 cm) in a 16 x 16 map, a counter along one wall with an apple on it."""
    frame = MapFrame(r0=8, c0=-8, size=16)
    free = np.zeros((16, 16), bool)
    free[6:10, 5:11] = True
    counter = (5, 8)  # the row above the room: world X = (8 - 5) * 0.25 = 0.75
    x, z = (frame.r0 - counter[0]) * 0.25, (frame.c0 + counter[1]) * 0.25
    key = ("Apple", counter)
    return SceneMap(frame, free, [key], {key: (2, 2)}, {key: (x, 0.95, z)})


def test_replica_renders_what_back_projects_onto_its_boxes():
    scene = small_scene()
    replica = ReplicaScene(scene)
    pose = Pose(ix=0, iz=0, rotation=90)  # cell (8, 8), facing +x: the counter 3 cells ahead
    rgb, depth, seg = replica.render(pose)
    assert rgb.shape == (300, 300, 3) and rgb.dtype == np.uint8 and seg.dtype == np.uint16
    apple = next(i for i, label in replica.instance_labels.items() if label == "Apple")
    assert apple >= FIRST_OBJECT and (seg == apple).sum() > 30
    points, pixels = depth_to_points(depth, replica.camera.intrinsics, replica.camera.pose(pose))
    ids = seg.ravel()[pixels]
    floor = points[ids == 1]
    assert np.abs(floor[:, 2]).max() < 0.01  # the floor's top is Z = 0
    box = next(b for b in replica.boxes if b.instance == apple)
    on_apple = points[ids == apple]
    assert (np.abs(on_apple - box.centre) <= np.array(box.half) + 0.01).all()
    obstacle, classes = replica.true_map()
    rows, cols, _ = replica.geometry.cells(np.array([box.centre]))
    assert classes["Apple"][rows[0], cols[0]] and obstacle[rows[0], cols[0]]
    assert not obstacle[8 * 5 + 2, 8 * 5 + 2]  # the agent's cell is free
    replica.close()


def _episode(actions: list[str]) -> AlfredEpisode:
    return AlfredEpisode.model_validate({
        "format": 1, "id": "valid_unseen/task/trial_T0/0/0", "split": "valid_unseen", "floor_plan": "FloorPlan1",
        "ann": 0, "subgoal": 0, "start": {"x": 0.0, "z": 0.0, "rotation": 90}, "instruction": "Go to the apple.",
        "target": {"type": "Apple", "object_id": "Apple|+00.75|+00.95|+00.00",
                   "position": {"x": 0.75, "y": 0.95, "z": 0.0}},
        "expert_actions": actions})


def test_a_recording_round_trips_and_bad_files_are_named(tmp_path):
    folder = record_episode(_episode(["MoveAhead", "RotateLeft"]), small_scene(), tmp_path / "ep")
    rec = Recording(folder)
    assert len(rec) == 3 and rec.meta["actions"] == ["MoveAhead", "RotateLeft", "Stop"]
    assert rec.instance_labels[rec.meta["target"]["instance"]] == "Apple"
    frame = rec.frame(1)
    assert frame.depth.dtype == np.uint16 and frame.pose == {"x": 0.25, "z": 0.0, "rotation": 90}
    assert frame.depth[150, 150] > 0 and (frame.seg == rec.meta["target"]["instance"]).any()
    obstacle, classes = rec.true_map()
    assert obstacle.shape == (80, 80) and "Apple" in classes

    meta = json.loads((folder / "episode.json").read_text())
    broken = tmp_path / "broken"
    shutil.copytree(folder, broken)
    del meta["poses"]
    (broken / "episode.json").write_text(json.dumps(meta))
    with pytest.raises(RecordingError, match="field 'poses' is missing"):
        Recording(broken)
    shutil.copytree(folder, tmp_path / "bad_depth")
    cv2.imwrite(str(tmp_path / "bad_depth" / "depth" / "000001.png"), np.zeros((300, 300), np.uint8))
    with pytest.raises(RecordingError, match="depth/000001.png: expected uint16"):
        Recording(tmp_path / "bad_depth").frame(1)


def test_replayed_maps_match_golden_statistics_and_fmm_actions(tmp_path):
    world = ReplicaWorld(ReplicaWorldConfig(recordings=str(RECORDINGS), gif=False))
    summary = world.run(build_planner({"type": "fmm"}), tmp_path, progress=False)
    assert summary["episodes"] == len(GOLDEN) == 8
    rows = [json.loads(line) for line in (tmp_path / "results.jsonl").read_text().splitlines()]
    for r in rows:
        assert r["map_cells"] == GOLDEN[r["id"]]["map_cells"], r["id"]
        assert r["actions"] == GOLDEN[r["id"]]["fmm_actions"], r["id"]
    # replay perception: the issue's bar for the obstacle map and the target
    assert summary["obstacle_iou"] >= 0.9 and summary["target_recall"] >= 0.95


def test_shipped_learned_detector_maps_the_held_out_recordings_at_the_issue_bar(tmp_path):
    """builtin:replica-seg never saw these valid_unseen frames; the issue asks semantic IoU >= 0.7."""
    world = ReplicaWorld(ReplicaWorldConfig(recordings=str(RECORDINGS), gif=False, detector={"type": "learned"}))
    summary = world.run(build_planner({"type": "fmm"}), tmp_path, progress=False)
    assert summary["episodes"] == 8 and summary["semantic_miou"] >= 0.7 and summary["target_recall"] >= 0.95


def test_swapping_the_backend_by_config_changes_only_the_planner(tmp_path):
    pip_cfg = load_config(CONFIGS / "replay-pip.yaml")
    fmm_cfg = load_config(CONFIGS / "replay-fmm.yaml")
    assert pip_cfg.world == fmm_cfg.world and pip_cfg.planner.type == "pip" and fmm_cfg.planner.type == "fmm"
    runs = {}
    for name, cfg in (("pip", pip_cfg), ("fmm", fmm_cfg)):
        world = ReplicaWorld(cfg.world.model_copy(update={"gif": name == "pip"}))
        world.run(build_planner(cfg.planner), tmp_path / name, progress=False, limit=2)
        runs[name] = [json.loads(line) for line in (tmp_path / name / "results.jsonl").read_text().splitlines()]
    for a, b in zip(runs["pip"], runs["fmm"]):
        assert a["id"] == b["id"] and a["map_cells"] == b["map_cells"] and a["obstacle_iou"] == b["obstacle_iou"]
    import imageio.v3 as iio

    frames = iio.imread(runs["pip"][0]["gif"])
    assert frames.shape[1] > 300 + 60, "no legend and caption strip under the 300-pixel camera | map row"


def test_a_detector_from_a_test_only_entry_point_is_picked_up_by_config(tmp_path, monkeypatch):
    (tmp_path / "my_detector.py").write_text(textwrap.dedent('''
        from typing import Literal
        import numpy as np
        from pydantic import BaseModel
        from perception.base import Detections, Detector

        class EverythingIsAnAppleConfig(BaseModel):
            type: Literal["apples"] = "apples"
            score: float = 0.5

        class EverythingIsAnApple(Detector):
            config_class = EverythingIsAnAppleConfig

            def __init__(self, config):
                self.config = config

            @classmethod
            def from_config(cls, config):
                return cls(config)

            def __call__(self, rgb, **frame):
                mask = np.ones((1,) + rgb.shape[:2], bool)
                return Detections(mask, ["Apple"], np.array([self.config.score], np.float32))
    '''))
    dist = tmp_path / "my_detector-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-detector\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[film_pip.detectors]\napples = my_detector:EverythingIsAnApple\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry.detectors, "_entry_points", None)  # discover again, with the new path
    cfg = ReplicaWorldConfig(recordings=str(RECORDINGS), gif=False, detector={"type": "apples", "score": 0.9})
    world = ReplicaWorld(cfg)
    detector, _ = world.modules()
    assert type(detector).__name__ == "EverythingIsAnApple" and detector.config.score == 0.9
    summary = world.run(build_planner({"type": "fmm"}), tmp_path / "out", progress=False, limit=1)
    assert summary["episodes"] == 1
    monkeypatch.setattr(registry.detectors, "_entry_points", None)


def test_perception_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"world.detector.min_pixel: unknown key \(allowed: ignore, min_pixels, type\)"):
        load_config(CONFIGS / "replay-pip.yaml", ["world.detector.min_pixel=3"])
    with pytest.raises(ConfigError, match="world.detector.type: unknown detector type 'yolo'"):
        load_config(CONFIGS / "replay-pip.yaml", ["world.detector.type=yolo"])
    with pytest.raises(ConfigError, match="world.depth.sigma"):
        load_config(CONFIGS / "replay-pip.yaml", ["world.depth.sigma=0.1"])  # sensor depth has no noise
    assert load_config(CONFIGS / "replay-pip.yaml", ["world.depth.type=noisy", "world.depth.sigma=0.1"])


def test_film_pip_run_prints_each_episode_and_resumes(tmp_path):
    from film_pip.cli import main

    args = ["run", str(CONFIGS / "replay-fmm.yaml"), "--output", str(tmp_path), "--limit", "2", "--quiet"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert res.output.count("obstacle IoU") == 2 and "ms/step" in res.output
    assert len(list(tmp_path.glob("*.gif"))) == 2 and (tmp_path / "results.summary.json").is_file()
    res = CliRunner().invoke(main, args)  # everything already done: nothing replayed again
    assert res.exit_code == 0 and "resuming: 2 episodes" in res.output and "obstacle IoU" not in res.output


def test_detector_training_runs_resumes_and_exports_a_loadable_checkpoint(tmp_path):
    from film_pip.training import train
    from perception.learned import LearnedDetector, LearnedDetectorConfig

    overrides = [f"train.output_dir={tmp_path}", "train.max_steps=2", "train.checkpoint_every=1", "train.batch_size=2",
                 f"world.detector_data.recordings={RECORDINGS}", "world.gif=false"]
    cfg = load_config(CONFIGS / "detector-learned.yaml", overrides)
    train(cfg, log=lambda _: None, progress=False)
    cfg = load_config(CONFIGS / "detector-learned.yaml", overrides[:1] + ["train.max_steps=3"] + overrides[2:])
    logs = []
    final = train(cfg, resume=True, log=logs.append, progress=False)
    assert any("resumed from" in m and "at step 2" in m for m in logs)
    steps = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert "final" in steps[-1] and steps[-1]["final"]["held_out_pixel"]["all_miou"] >= 0.0
    detector = LearnedDetector.from_config(LearnedDetectorConfig(checkpoint=str(final)))
    det = detector(Recording(sorted(RECORDINGS.glob("trial_*"))[0]).frame(0).rgb)
    assert det.masks.shape[1:] == (300, 300) and len(det.labels) == len(det.scores)


def test_detector_crops_draw_a_rare_object_class_as_often_as_a_common_one():
    from adapters.replica.detector_training import crops, object_pixels

    labels = np.zeros((2, 64, 64), np.int16)
    labels[0, 10:40, 10:40] = 4  # 900 pixels of a common class
    labels[1, 50:52, 50:52] = 5  # 4 pixels of a rare one
    objects = object_pixels(labels)
    assert [len(o) for o in objects] == [900, 4]
    rgb = np.zeros((2, 64, 64, 3), np.uint8)
    _, y = crops(rgb, labels, objects, 400, 16, np.random.default_rng(0), on_object=1.0)
    rare = (y == 5).flatten(1).any(1).float().mean().item()
    assert y.dtype == torch.int64 and 0.4 < rare < 0.6


def test_replica_palette_keeps_every_alfred_type_apart_in_chromaticity():
    from adapters.replica.palette import ALFRED_OBJECT_TYPES, STUFF_COLOURS, chromaticity, replica_colour

    colours = np.array([replica_colour(t) for t in ALFRED_OBJECT_TYPES] + list(STUFF_COLOURS.values()))
    chroma = chromaticity(colours)
    n = len(ALFRED_OBJECT_TYPES)  # each object type against every other colour (floor and wall are close)
    gap = np.linalg.norm(chroma[:n, None] - chroma[None], axis=-1) + np.eye(n, len(chroma))
    assert gap.min() > 0.06 and colours.max() <= 0.92


def test_closed_loop_plays_live_frames_under_the_map_level_rules(tmp_path):
    from adapters.alfred.data import AlfredDataError, iter_trajectories
    from adapters.alfred.episodes import EpisodeError, build_episodes

    traj = next(t for t in iter_trajectories("valid_unseen", limit=1) if not isinstance(t, AlfredDataError))
    episode = next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError))
    episode = episode.model_copy(update={"max_steps": 12})
    cfg = load_config(CONFIGS / "replica-fmm.yaml")
    world = ReplicaWorld(cfg.world)
    summary = world.evaluate(build_planner(cfg.planner), [episode], output=tmp_path / "r.jsonl", progress=False)
    result = json.loads((tmp_path / "r.jsonl").read_text())
    assert result["id"] == episode.id and len(result["poses"]) == result["steps"] + 1 <= 13
    assert summary["episodes"] == 1 and set(summary["ms_per_step"]) == {"render", "perception", "mapping", "planning"}
    assert summary["ms_per_step"]["render"] > 0 and summary["ms_per_step"]["mapping"] > 0
    assert json.loads((tmp_path / "r.summary.json").read_text())["ms_per_step"] == summary["ms_per_step"]


def test_the_map_level_camera_view_sees_what_the_replica_camera_sees():
    from adapters.alfred.data import AlfredDataError, iter_trajectories
    from adapters.alfred.episodes import EpisodeError, build_episodes
    from adapters.film.geometry import integrate
    from adapters.alfred.visibility import CameraView, RayView
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig

    world = AlfredNavWorld(AlfredNavWorldConfig())
    traj = next(t for t in iter_trajectories("valid_unseen", limit=1) if not isinstance(t, AlfredDataError))
    episode = next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError))
    scene = world.scene(episode)
    replica = ReplicaScene(scene)
    scores = {"camera": [0, 0, 0, 0], "ray": [0, 0, 0, 0]}  # cells in both, in either; objects in both, seen
    try:
        for pose in integrate(episode.start_pose, episode.expert_actions)[:12]:
            cell, heading = scene.frame.cell(pose.ix, pose.iz), scene.frame.film_o(pose.rotation)
            true_cells, true_objects = replica.camera_sees(pose)
            for name, view in (("camera", CameraView()), ("ray", RayView())):
                cells, objects = view.look(scene, cell, heading)
                s = scores[name]
                s[0] += (cells & true_cells).sum(); s[1] += (cells | true_cells).sum()  # noqa: E702
                s[2] += len(objects & true_objects); s[3] += len(objects | true_objects)  # noqa: E702
    finally:
        replica.close()
    cam, ray = ({k: (s[0] / s[1], s[2] / max(s[3], 1)) for k, s in scores.items()}[k] for k in ("camera", "ray"))
    assert cam[0] > 0.6 and cam[0] > ray[0] + 0.15  # cell IoU
    assert cam[1] > ray[1]  # object IoU
