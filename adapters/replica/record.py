"""``film-pip record``: replay ALFRED experts in replica scenes and write recordings (format 1)."""

from __future__ import annotations

import random
from collections.abc import Callable
from pathlib import Path

from tqdm.auto import tqdm

from adapters.alfred.data import AlfredDataError, iter_trajectories, load_floor_plan, resolve_root
from adapters.alfred.episodes import AlfredEpisode, EpisodeError, build_episodes
from adapters.film.geometry import integrate
from adapters.alfred.scene import SceneMap, build_scene
from adapters.replica.recording import write_frame, write_meta
from adapters.replica.scene import FilmCamera, ReplicaScene


def folder_name(episode_id: str) -> str:
    """``<split>/<task>/<trial>/<ann>/<subgoal>`` -> ``<trial>-<ann>-<subgoal>`` (a trial is unique)."""
    parts = episode_id.split("/")
    return "-".join(parts[-3:]) if len(parts) >= 3 else episode_id.replace("/", "-")


def target_instance(replica: ReplicaScene, episode: AlfredEpisode) -> int | None:
    """The instance id of the episode's target object in the replica."""
    t = episode.target
    key = (t.type, replica.scene.frame.cell_of(t.position.x, t.position.z))
    return next((inst for inst, k in replica.object_keys.items() if k == key), None)


def record_episode(episode: AlfredEpisode, scene: SceneMap, out: Path, camera: FilmCamera | None = None,
                   replica: ReplicaScene | None = None) -> Path:
    """Render the expert's poses of one episode (its actions, then Stop) into ``out``."""
    replica = replica or ReplicaScene(scene, camera)
    camera = replica.camera
    actions = list(episode.expert_actions) + ["Stop"]
    poses = integrate(episode.start_pose, episode.expert_actions)
    for k, pose in enumerate(poses):
        rgb, depth, seg = replica.render(pose)
        write_frame(out, k, rgb, depth, seg)
    f = scene.frame
    meta = {
        "id": episode.id,
        "scene": {"floor_plan": episode.floor_plan, "trajectory": episode.trajectory_key,
                  "map_frame": {"r0": f.r0, "c0": f.c0, "size": f.size},
                  "map_geometry": replica.geometry.as_dict()},
        "camera": {"width": camera.width, "height": camera.height, "hfov_deg": camera.hfov_deg,
                   "height_m": camera.height_m, "horizon_deg": camera.horizon_deg,
                   "intrinsics": camera.intrinsics.as_dict()},
        "instruction": episode.instruction, "task_desc": episode.task_desc,
        "target": {**episode.target.model_dump(mode="json"), "instance": target_instance(replica, episode)},
        "categories": scene.object_types(),
        "instance_labels": {str(k): v for k, v in sorted(replica.instance_labels.items())},
        "actions": actions, "poses": [p.as_dict() for p in poses],
    }
    obstacle, classes = replica.true_map()
    return write_meta(out, meta, obstacle, classes)


def record(split: str, n: int, out: str | Path, seed: int = 0, alfred_root: str | None = None,
           max_actions: int | None = None, log: Callable[[str], None] = print) -> list[Path]:
    """Record ``n`` episodes of ``split`` drawn with ``seed`` (optionally only experts of at most
    ``max_actions`` moves), one folder each under ``out``."""
    root = resolve_root(alfred_root)
    episodes: list[tuple[AlfredEpisode, object]] = []
    for traj in iter_trajectories(split, root):
        if isinstance(traj, AlfredDataError):
            log(f"skipped: {traj}")
            continue
        for ep in build_episodes(traj):
            if isinstance(ep, EpisodeError):
                log(f"skipped: {ep}")
            elif max_actions is None or len(ep.expert_actions) <= max_actions:
                episodes.append((ep, traj))
    random.Random(seed).shuffle(episodes)
    written, scenes = [], {}
    for ep, traj in tqdm(episodes[:n], desc="record", unit="episode"):
        key = ep.trajectory_key
        if key not in scenes:
            scenes[key] = build_scene(traj, load_floor_plan(traj.floor_plan, root))
        written.append(record_episode(ep, scenes[key], Path(out) / folder_name(ep.id)))
    return written
