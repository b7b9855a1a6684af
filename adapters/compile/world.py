"""The CompILE world as a film-pip world entry: episodes, training data and evaluation."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterator, Literal

import numpy as np
from tqdm.auto import tqdm
from pydantic import Field

from adapters.compile import commands
from adapters.compile.episodes import Episode, EpisodeError, episode_line, read_episodes
from adapters.compile.evaluate import evaluate
from adapters.compile.generator import VOCABULARY, generate_episodes
from adapters.compile.task import CompileTask, canvas_specials
from film_pip.config import DataConfig, OnTheFlyConfig, TypedConfig
from film_pip.data import DatasetBuilder, PlanDataset
from film_pip.grid import gaussian_blob, in_grid, move_action, step_cell
from film_pip.types import PlanRequest
from film_pip.world import World



class CompileWorldConfig(TypedConfig):
    type: Literal["compile"] = "compile"
    setting: Literal["mo1g", "p-mo2g"] = "mo1g"
    size: tuple[int, int] = (16, 16)
    vocabulary: list[str] = Field(default_factory=lambda: list(VOCABULARY))
    obstacles_first: bool = Field(True, description="False = the authors' easier generator")
    view_radius: int = Field(6, ge=1, description="P-MO2G's Chebyshev view radius")
    max_steps: int = Field(64, ge=1)
    goal_sigma: float = Field(1.5, ge=0, description="belief blob width while the target is unseen")
    mark_visited: bool = Field(False, description="show the agent's trail as 'visited' cells")


class CompileWorld(World):
    config_class = CompileWorldConfig
    name = "compile"
    capabilities = frozenset({"generate", "training_set", "quick_eval", "plan", "viz", "demo",
                              "expert_rollouts"})

    @classmethod
    def commands(cls) -> list:
        return [("episodes", commands.episodes_command)]

    def reference_planner(self):
        from film_pip.planners.oracle import OraclePlanner
        return OraclePlanner()

    def episode_line(self, episode: Episode) -> str:
        return episode_line(episode)

    def generate(self, n: int, seed: int, phrasings: str = "canonical") -> list[Episode]:
        c = self.config
        return generate_episodes(c.setting, n, seed, size=tuple(c.size), vocabulary=c.vocabulary,
                                 phrasings=phrasings, obstacles_first=c.obstacles_first,
                                 view_radius=c.view_radius, max_steps=c.max_steps)

    def make_task(self, episode: Episode) -> CompileTask:
        return CompileTask(episode, mark_visited=self.config.mark_visited)

    def vocabulary(self) -> list[str]:
        return canvas_specials(self.config.mark_visited) + list(self.config.vocabulary)

    def _episodes(self, data: DataConfig, log) -> list[Episode]:
        if not data.episodes_file:
            return self.generate(data.episodes, data.seed, data.phrasings)
        episodes = []
        for item in read_episodes(data.episodes_file):
            if isinstance(item, EpisodeError):
                log(f"skipped: {item}")
            else:
                episodes.append(item)
        return episodes

    def training_set(self, data: DataConfig, log=print) -> PlanDataset:
        """Expert states: the agent at points along the expert path, the rest of it as target."""
        episodes = self._episodes(data, log)
        rng = np.random.default_rng(data.seed + 7)
        builder = DatasetBuilder(self.vocabulary())
        for ep in tqdm(episodes, desc="compile states", dynamic_ncols=True, mininterval=2.0):
            self.add_expert_states(builder, ep, rng, data.states_per_episode)
            for _ in range(data.offpath_states):
                self.add_offpath_state(builder, ep, rng, data.max_detour)
        return builder.build()

    def expert_rollouts(self, data: DataConfig, log=print) -> Iterator[list[tuple[PlanRequest, int]]]:
        """The offline-RL export (film_pip/offline_dataset.py): every state of each expert episode with the
        expert's move, then ``data.offpath_states`` rollouts per episode that start off the path."""
        rng = np.random.default_rng(data.seed + 7)
        for ep in tqdm(self._episodes(data, log), desc="compile rollouts", dynamic_ncols=True, mininterval=2.0):
            task = self.make_task(ep)
            yield self._rollout(task, task.expert_path())
            for _ in range(data.offpath_states):
                task = self.make_task(ep)
                if self._detour(task, rng, data.max_detour):
                    route = task.expert_path(start=task.agent,
                                             via_reference=task.reference_cell not in task.trajectory)
                    yield self._rollout(task, route)

    @staticmethod
    def _rollout(task: CompileTask, route: list | None) -> list[tuple[PlanRequest, int]]:
        steps: list[tuple[PlanRequest, int]] = []
        if route is None or task.done:
            return steps
        for a, b in zip(route, route[1:]):
            move = move_action(a, b)
            steps.append((task.plan_request(), move))
            task.step(move)
        return steps if task.success else []

    @staticmethod
    def _detour(task: CompileTask, rng: np.random.Generator, max_detour: int) -> bool:
        """Walk part of the expert path, then a few random moves that neither collide nor end the episode;
        False where the path is too short for it."""
        path = task.expert_path()
        if path is None or len(path) < 3:
            return False
        k = int(rng.integers(0, len(path) - 2))
        for a, b in zip(path[:k], path[1:k + 1]):
            task.step(move_action(a, b))
        for _ in range(int(rng.integers(1, max_detour + 1))):
            moves = []
            for a in range(4):
                nxt = step_cell(task.agent, a)
                if in_grid(nxt, task.shape) and not task.obstacles[nxt] and nxt != task.target_cell:
                    moves.append(a)
            if not moves:
                break
            task.step(int(rng.choice(moves)))
        return True

    def add_expert_states(self, builder: DatasetBuilder, ep: Episode, rng: np.random.Generator,
                          states: int) -> None:
        task = self.make_task(ep)
        path = task.expert_path()
        if path is None or len(path) < 2:
            return
        last = len(path) - 2  # the final state still has one move to make
        picks = {0} | {int(k) for k in rng.integers(0, last + 1, size=max(0, states - 1))}
        for k in range(last + 1):
            if k in picks:
                builder.add(task.labels(), task.label_names, ep.instruction,
                            self._path_target(path[k:]), self._goal_target(task))
            if k < last:
                task.step(move_action(path[k], path[k + 1]))

    def add_offpath_state(self, builder: DatasetBuilder, ep: Episode, rng: np.random.Generator,
                          max_detour: int) -> None:
        """Walk part of the expert path, then a few random moves, and label the expert's route on."""
        task = self.make_task(ep)
        if not self._detour(task, rng, max_detour):
            return
        route = task.expert_path(start=task.agent, via_reference=task.reference_cell not in task.trajectory)
        if route is None or task.done:
            return
        builder.add(task.labels(), task.label_names, ep.instruction, self._path_target(route),
                    self._goal_target(task))

    def _path_target(self, cells) -> np.ndarray:
        target = np.zeros(tuple(self.config.size), dtype=np.uint8)
        for cell in cells:
            target[cell] = 1
        return target

    def _goal_target(self, task: CompileTask) -> np.ndarray:
        if task.target_seen:
            return gaussian_blob(task.shape, task.target_cell, 0)
        return gaussian_blob(task.shape, task.target_cell, self.config.goal_sigma)

    def read(self, path: str | Path):
        return read_episodes(path)

    def evaluate(self, planner, items, otf=None, **kwargs) -> dict:
        return evaluate(planner, items, otf or OnTheFlyConfig(), make_task=self.make_task, **kwargs)

    def plan_once(self, planner, episode: Episode, picture: str | Path) -> dict:
        return commands.plan_once(self.make_task(episode), planner, picture)

    def draw_results(self, results, episodes, out_dir, limit: int = 20, gif: bool = False, log=print) -> list[Path]:
        return commands.draw_results(results, episodes, out_dir, limit, gif, log)

    def demo(self, out_dir: str | Path, n: int, seed: int, echo=print) -> dict:
        """The shipped planner of this setting (``builtin:compile-<setting>``) on n fresh episodes, run as
        its training config ran it (the checkpoint keeps that config's world, planner and on-the-fly
        sections)."""
        from film_pip.config import load_config
        from film_pip.planners import build_planner
        from film_pip.planners.pip import resolve_checkpoint

        spec = f"builtin:compile-{self.config.setting}"
        info = json.loads((resolve_checkpoint(spec) / "planner_config.json").read_text())
        run = info["run"]
        cfg = load_config(raw={"world": info["world"], "planner": {**run["planner"], "checkpoint": spec},
                               "onthefly": run["onthefly"]})
        world = CompileWorld(cfg.world)
        return commands.demo(world, build_planner(cfg.planner), cfg.onthefly, out_dir, n, seed, echo)

    def quick_eval(self, planner, n: int, seed: int, otf=None) -> dict:
        """Executed SR on n fresh held-out episodes, for learning curves."""
        s = evaluate(planner, self.generate(n, seed, "canonical"), otf or OnTheFlyConfig(), batch_size=n,
                     progress=False, make_task=self.make_task)
        return {"executed_sr": round(s["executed_sr"], 2), "path_f1": round(s["path_f1"], 2)}
