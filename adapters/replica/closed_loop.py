"""The full agent live in a replica: render -> perceive -> map -> plan -> act, replanning on the fly.

The rules of an episode are the map-level ones of docs/worlds.md (``AlfredNavTask``: moves onto
free cells only, success within 1.5 m facing the target); what changes is what the planner is
shown. Instead of the cells and objects that the map-level view says are visible, it gets the map
that perception and mapping built from the frames the replica rendered at the poses the agent
actually reached.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from adapters.alfred.data import resolve_root
from adapters.alfred.episodes import AlfredEpisode
from adapters.alfred.play import SceneCache, play_episode, result_lines
from adapters.alfred.scene import SceneMap
from adapters.alfred.summary import summarize as summarize_nav
from adapters.alfred.task import AlfredNavTask
from adapters.film.geometry import FILM_CELLS
from adapters.replica.pipeline import Pipeline
from adapters.replica.scene import FilmCamera, ReplicaScene
from film_pip.episode_files import evaluate_episodes
from mapping.canvas import pool_max


class ReplicaNavTask(AlfredNavTask):
    def __init__(self, episode: AlfredEpisode, scene: SceneMap, replica: ReplicaScene, pipeline: Pipeline):
        self.replica, self.pipeline = replica, pipeline
        self.render_seconds = 0.0
        self._inputs: dict | None = None
        super().__init__(episode, scene, observability="partial")

    def _look(self) -> None:
        cell = self.cell
        if self.scene.frame.inside(cell):
            self.visited[cell] = True
        started = time.perf_counter()
        rgb, depth, seg = self.replica.render(self.pose)
        self.render_seconds += time.perf_counter() - started
        self._inputs = self.pipeline.step(rgb, depth, self.pose, seg=seg, instance_labels=self.replica.instance_labels)
        self.observed = pool_max(self.pipeline.mapper.grid.explored, FILM_CELLS)  # canvas cells seen, for pictures

    def planner_inputs(self, categories: list[str]) -> dict:
        return self._inputs


class ReplicaNavWorld:
    """ALFRED navigation where every frame is rendered and mapped (``world.type: replica`` eval). It
    composes ALFRED's scenes and episode play with the replica's renderer and perception pipeline."""

    def __init__(self, replica_config, detector, depth_source):
        self.config = replica_config
        self.scene = SceneCache(resolve_root(replica_config.alfred_root))
        self.detector, self.depth_source = detector, depth_source  # built once, shared by every episode
        self.camera = FilmCamera()
        self._replica: tuple[str, ReplicaScene] | None = None  # one live pybullet scene at a time

    def replica(self, episode: AlfredEpisode) -> ReplicaScene:
        key = episode.trajectory_key
        if self._replica is None or self._replica[0] != key:
            if self._replica is not None:
                self._replica[1].close()
            self._replica = (key, ReplicaScene(self.scene(episode), self.camera))
        return self._replica[1]

    def make_task(self, episode: AlfredEpisode) -> ReplicaNavTask:
        scene, replica = self.scene(episode), self.replica(episode)
        cam = self.camera
        pipeline = Pipeline(self.detector, self.depth_source, scene.frame, cam.intrinsics, scene.object_types(), episode.target.type,
                            cam.height_m, cam.horizon_deg, **self.config.mapping.model_dump())
        return ReplicaNavTask(episode, scene, replica, pipeline)

    def play(self, planner, episode: AlfredEpisode, record: list | None = None) -> tuple[ReplicaNavTask, dict]:
        task, stats = play_episode(self.make_task(episode), planner, self.config.search, self.config.arrival, record)
        stats["render_seconds"] = round(task.render_seconds, 4)
        stats.update({f"{k}_seconds": round(v, 4) for k, v in task.pipeline.seconds.items()})
        return task, stats

    def evaluate(self, planner, items, *, output, progress: bool = True, log=None) -> dict:
        return evaluate_episodes(items, output, lambda ep: result_lines(lambda e: self.play(planner, e), ep),
                                 summarize_closed_loop, progress=progress, log=log)


def summarize_closed_loop(results: Path, metrics: Path) -> dict:
    """The map-level summary plus ms per step of every stage (render, perception, mapping, planning)."""
    summary = summarize_nav(results, metrics)
    side = [json.loads(line) for line in metrics.read_text().splitlines() if line.strip()] if metrics.is_file() else []
    steps = sum(json.loads(line)["steps"] for line in results.read_text().splitlines() if line.strip())
    frames = steps + len(side)  # one frame before each action, plus the first
    stages = {}
    for stage in ("render", "perception", "mapping", "planning"):
        total = sum(m.get(f"{stage}_seconds", 0.0) for m in side)
        stages[stage] = round(1000.0 * total / max(frames if stage != "planning" else steps, 1), 2)
    summary["ms_per_step"] = stages
    summary["ms_per_step_mapping_plus_planning"] = round(stages["mapping"] + stages["planning"], 2)
    return summary


def evaluate_closed_loop(world, planner, items, *, output, progress: bool = True, log=None) -> dict:
    nav = ReplicaNavWorld(world.config, *world.modules())
    return nav.evaluate(planner, items, output=output, progress=progress, log=log)
