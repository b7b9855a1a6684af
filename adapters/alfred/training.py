"""PIP training states from ALFRED's train split, drawn exactly as the FILM slot will see them.

A state is the agent at a pose of the expert's subgoal, with what it has seen so far. The canvas is
made by the same code path as at planning time (``AlfredNavTask.planner_inputs`` -> FILM's 5 cm maps
-> ``canvas_request`` pooled x5), so training and planning never disagree about the map. Targets:
- path: the 25 cm cells the expert still occupies, from this pose to the end of the subgoal;
- goal: the expert's final cell, where the agent must stand (``goal_at: stand``), or the target
  object's own cell (``goal_at: object``, which grounds the instruction in one object instance);
  one-hot once the target object has been seen, a belief blob (``goal_sigma``) before.
A share of the episodes (``train_full_fraction``) is drawn fully observed, so the one checkpoint
also knows maps without unknown cells (the ``full`` setting).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterator

import numpy as np
from tqdm.auto import tqdm

from adapters.alfred.data import (AlfredDataError, floor_plan_of, iter_trajectories, load_floor_plan,
                                 trajectory_files)
from adapters.alfred.episodes import AlfredEpisode, EpisodeError, build_episodes, read_episodes
from adapters.film.geometry import integrate
from adapters.alfred.scene import build_scene
from adapters.alfred.task import AlfredNavTask
from adapters.alfred.visibility import view_of
from adapters.film.planner import canvas_request, instruction_of
from film_pip.data import DatasetBuilder, PlanDataset
from film_pip.grid import gaussian_blob
from film_pip.types import SPECIAL_LABELS


def instruction_text(ep: AlfredEpisode, read_next: bool = False) -> str:
    info = {"instruction": ep.instruction, "task_desc": ep.task_desc}
    if read_next:
        info["next_instruction"] = ep.next_instruction
    return instruction_of(info)


def train_episodes(world, data, log: Callable[[str], None]) -> Iterator[tuple[AlfredEpisode, object]]:
    """(episode, scene) pairs from the episode file or the train split, ``data.episodes`` at most."""
    held = set(world.config.holdout_floor_plans)
    if data.episodes_file:
        items = [e for e in read_episodes(data.episodes_file)]
        eps = [e for e in items if not isinstance(e, EpisodeError) and e.floor_plan not in held]
        for bad in (e for e in items if isinstance(e, EpisodeError)):
            log(f"skipped: {bad}")
        rng = random.Random(data.seed)
        rng.shuffle(eps)
        for ep in eps[: data.episodes]:
            yield ep, world.scene(ep)
        return
    files = [f for f in trajectory_files("train", world.root) if floor_plan_of(f) not in held]
    random.Random(data.seed).shuffle(files)
    n = 0
    for traj in iter_trajectories("train", world.root, files=files):
        if isinstance(traj, AlfredDataError):
            log(f"skipped: {traj}")
            continue
        try:
            scene = build_scene(traj, load_floor_plan(traj.floor_plan, world.root), world.config.map_size)
        except AlfredDataError as err:
            log(f"skipped: {err}")
            continue
        for ep in build_episodes(traj):
            if isinstance(ep, EpisodeError):
                continue
            yield ep, scene
            n += 1
            if n >= data.episodes:
                return


def training_set(world, data, log: Callable[[str], None] = print, progress: bool = True) -> PlanDataset:
    c = world.config
    builder = DatasetBuilder(list(SPECIAL_LABELS))
    rng = np.random.default_rng(data.seed + 7)
    bar = tqdm(total=data.episodes, desc="alfred states", disable=not progress, dynamic_ncols=True)
    for ep, scene in train_episodes(world, data, log):
        bar.update(1)
        poses = integrate(ep.start_pose, ep.expert_actions)
        observability = "full" if rng.random() < c.train_full_fraction else c.observability
        task = AlfredNavTask(ep, scene, observability, view_of(c, training=True))
        categories = scene.object_types()
        cells = [scene.frame.cell(p.ix, p.iz) for p in poses]
        if not all(scene.frame.inside(x) for x in cells):
            continue
        several = sum(t == ep.target.type for t, _ in scene.objects) > 1
        extra = c.train_multi_instance_states if several else 0
        picks = {0} | {int(k) for k in rng.integers(0, len(poses), size=max(0, data.states_per_episode - 1 + extra))}
        start_heading = scene.frame.film_o(ep.start_pose.rotation)
        text = instruction_text(ep, c.next_step_instruction)
        for k, action in enumerate(ep.expert_actions + ["Stop"]):
            if k in picks:
                request = canvas_request(task.planner_inputs(categories), categories, text,
                                         task.visited, start_heading)
                path = np.zeros(request.shape, np.uint8)
                for cell in cells[k:]:
                    path[cell] = 1
                sigma = 0.0 if task.target_found() else c.goal_sigma
                goal_cell = task.target_cell if c.goal_at == "object" else cells[-1]
                goal = gaussian_blob(request.shape, goal_cell, sigma)
                turns = request.turns_to(c.canvas_frame)
                builder.add(np.rot90(request.labels, turns), request.label_names,
                            text, np.rot90(path, turns), np.rot90(goal, turns))
            if action != "Stop":
                task.step(action)
    bar.close()
    return builder.build()
