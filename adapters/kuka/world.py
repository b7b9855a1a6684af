"""The Kuka world (docs/worlds.md) as a film-pip world: episodes, play with physics, and scoring.

A planner paints one plan per pick-and-place on the 24 x 24 canvas of the current scene, from the
sentences it may see; psi reads the cube to pick and the cube to place it on from the paint and
plays the move in pybullet; the next plan starts from the scene that resulted (on the fly).
``planner.type=expert`` plays the scripted IK expert instead (the upper bound).
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from adapters.kuka import commands
from adapters.kuka.canvas import SIZE, cell_of, label_canvas, label_name
from adapters.kuka.episodes import COLOURS, EpisodeError, KukaEpisode, generate_episode, read_episodes
from adapters.kuka.instructions import ONEHOT_VOCABULARY, planner_text
from adapters.kuka.psi import read_plan
from adapters.kuka.sim import KukaScene
from adapters.kuka.expert import next_move
from adapters.kuka.task import KukaTask, expert_move
from adapters.kuka.training import expert_paint, pick_place_rollouts, training_set
from film_pip.config import TypedConfig
from film_pip.episode_files import evaluate_episodes
from film_pip.planners.expert import ExpertPlanner
from film_pip.types import Plan, PlanRequest
from film_pip.world import World


class KukaWorldConfig(TypedConfig):
    type: Literal["kuka"] = "kuka"
    task: Literal["stack", "rearrange"] = Field("stack", description="quick_eval's task")
    mode: Literal["single", "multi"] = Field("multi", description="quick_eval's mode")
    instructions: Literal["language", "onehot"] = Field(
        "language", description="what the planner reads: the sentences, or one-hot constraint tokens")
    expert_order: Literal["colour", "listed"] = Field(
        "colour", description="of two ready pairs (rearrange), which the expert and the training "
        "states take first: the top earlier in COLOURS, or the constraint listed first")
    train_tasks: list[Literal["stack", "rearrange"]] = Field(["stack", "rearrange"], min_length=1,
                                                             description="training: tasks drawn in turn")
    train_modes: list[Literal["single", "multi"]] = Field(
        ["single", "multi"], min_length=1, description="training: modes drawn in turn, each with every task "
        "of train_tasks (a name listed twice is drawn twice as often)")
    eval_instructions: list[Literal["simple", "complex", "dev", "grammar"]] = Field(
        ["simple"], min_length=1, description="quick_eval's phrasings, each scored apart (the learning curve); "
        "dev = the paraphrases settings are chosen on, never reported")
    plan_samples: int = Field(1, ge=1, description="plans drawn (in one batch) per pick-and-place; "
                              "the move most of them read wins, the earliest drawn on a tie")


class KukaWorld(World):
    config_class = KukaWorldConfig
    name = "kuka"
    capabilities = frozenset({"generate", "training_set", "quick_eval", "plan", "pick_place_rollouts"})

    def __init__(self, config: KukaWorldConfig | None = None):
        super().__init__(config)
        self._scene: KukaScene | None = None

    @property
    def scene(self) -> KukaScene:
        if self._scene is None:
            self._scene = KukaScene()
        return self._scene

    @classmethod
    def commands(cls) -> list:
        return [("episodes", commands.episodes_command)]

    def reference_planner(self):
        return ExpertPlanner()

    def read(self, path: str | Path):
        return read_episodes(path)

    def generate(self, n: int, seed: int) -> list[KukaEpisode]:
        """n fresh episodes of the configured task and mode, on the simple templates."""
        return [generate_episode(self.config.task, self.config.mode, i, seed, "simple") for i in range(n)]

    def episode_line(self, episode: KukaEpisode) -> str:
        return episode.line()

    def training_set(self, data, log=print):
        return training_set(self, data, log)

    def plan_once(self, planner, episode: KukaEpisode, picture: str | Path) -> dict:
        """The first move painted for the episode's opening scene (the expert's, painted as it is
        taught, for ``planner.type=expert``), drawn with the move psi reads from it."""
        task = KukaTask(episode, self.scene, self.config.expert_order)
        blocks = task.blocks()
        if isinstance(planner, ExpertPlanner):
            path, goal = expert_paint(blocks, *next_move(task.build_order, blocks))
            plan = Plan(path_map=path.astype(np.float32), goal_map=goal, waypoints=[], actions=[])
        else:
            plan = planner.plan(self.request(task))
        return commands.plan_once(episode, blocks, plan, picture)

    def request(self, task: KukaTask) -> PlanRequest:
        return self.view(task.blocks(), task.visible_instructions(), task.visible_constraints())

    def view(self, blocks: dict, sentences: list[str], constraints: list[tuple[str, str]]) -> PlanRequest:
        """What the planner sees of ``blocks`` with the visible ``sentences`` (or their constraints' tokens)."""
        labels, names = label_canvas(blocks)
        text = planner_text(sentences, constraints, self.config.instructions)
        return PlanRequest(labels=labels, label_names=names, passable=np.ones((SIZE, SIZE), bool), agent=(0, 0),
                           instruction=text)

    def vocabulary(self) -> list[str]:
        """The labels and one-hot tokens a pick-and-place baseline reads (film_pip/planners/pick_place.py)."""
        return list(ONEHOT_VOCABULARY)

    def pick_place_objects(self) -> list[str]:
        return [label_name(c) for c in COLOURS]

    def pick_place_rollouts(self, data, log=print):
        return pick_place_rollouts(self, data, log)

    def play(self, planner, episode: KukaEpisode) -> tuple[KukaTask, dict]:
        task = KukaTask(episode, self.scene, self.config.expert_order)
        stats = {"plans": 0, "denoiser_calls": 0, "planning_seconds": 0.0}
        planner.reset({"instruction": " ".join(episode.instructions)})
        while not task.done:
            if isinstance(planner, ExpertPlanner):
                pick, place = expert_move(task)
            else:
                started = time.perf_counter()
                plans = planner.plan_batch([self.request(task)] * self.config.plan_samples)
                blocks = task.blocks()
                moves = [read_plan(p.path_map, p.goal_map, blocks) for p in plans]
                top, place = max(moves, key=moves.count)  # max keeps the first of equal counts
                pick = cell_of(*blocks[top][:2])
                stats["plans"] += 1
                stats["denoiser_calls"] += plans[0].denoiser_calls
                stats["planning_seconds"] += time.perf_counter() - started
            task.move(pick, place)
        return task, stats

    def quick_eval(self, planner, n: int, seed: int, otf=None) -> dict:
        """Satisfied share on n fresh episodes of the configured task and mode, for learning curves: one
        figure per phrasing of ``eval_instructions`` (``satisfied`` for the simple templates)."""
        import tempfile

        out = {}
        for kind in self.config.eval_instructions:
            eps = [generate_episode(self.config.task, self.config.mode, i, 10_000 + seed, kind) for i in range(n)]
            with tempfile.TemporaryDirectory() as tmp:
                s = self.evaluate(planner, eps, output=Path(tmp) / "r.jsonl", progress=False, log=lambda _: None)
            out["satisfied" if kind == "simple" else f"satisfied_{kind}"] = round(s["satisfied_pct"], 2)
        return out

    def evaluate(self, planner, items: Iterable[KukaEpisode | EpisodeError], otf=None, *, output: str | Path,
                 progress: bool = True, log=None, **_: object) -> dict:
        """Play every episode, append one result line each (resumable), return and write the summary."""
        def play_one(ep: KukaEpisode) -> tuple[dict, dict]:
            physics_before = self.scene.stats.physics_seconds
            started = time.perf_counter()
            task, stats = self.play(planner, ep)
            return task.result_line(), {
                "id": ep.id, "task": ep.task, "mode": ep.mode, "moves": len(task.moves),
                "wall_seconds": round(time.perf_counter() - started, 4),
                "physics_seconds": round(self.scene.stats.physics_seconds - physics_before, 4),
                **{k: round(v, 4) if isinstance(v, float) else v for k, v in stats.items()}}

        return evaluate_episodes(items, output, play_one, summarize, progress=progress, log=log)


def summarize(results: Path, metrics: Path) -> dict:
    """Satisfied / specified constraints over all episodes (Table 3's figure), and the time split."""
    res = [json.loads(line) for line in results.read_text().splitlines() if line.strip()]
    side = [json.loads(line) for line in metrics.read_text().splitlines() if line.strip()] if metrics.is_file() else []
    if not res:
        return {"episodes": 0}
    total = sum(r["total"] for r in res)
    mean = lambda key: float(np.mean([m.get(key, 0.0) for m in side])) if side else 0.0  # noqa: E731
    return {
        "episodes": len(res),
        "satisfied_pct": 100.0 * sum(r["satisfied"] for r in res) / max(total, 1),
        "episodes_all_satisfied_pct": 100.0 * sum(r["satisfied"] == r["total"] for r in res) / len(res),
        "wall_seconds_per_episode": mean("wall_seconds"),
        "physics_seconds_per_episode": mean("physics_seconds"),
        "planning_seconds_per_episode": mean("planning_seconds"),
        "denoiser_calls_per_episode": mean("denoiser_calls"),
    }
