"""ALFRED navigation episodes played through the FILM planner slot: the scenes, one episode's play and
its result lines. The map-level world (``adapters.alfred.world``) and the replica's closed loop
(``adapters.replica.closed_loop``) both compose these; neither is built on the other.
"""

from __future__ import annotations

from pathlib import Path

from adapters.alfred.data import AlfredDataError, iter_trajectories, load_floor_plan, load_trajectory
from adapters.alfred.episodes import AlfredEpisode, EpisodeError, build_episodes
from adapters.alfred.scene import SceneMap, build_scene
from adapters.alfred.task import AlfredNavTask
from adapters.film.arrival import ArrivalConfig
from adapters.film.conventions import ACTION_NAMES
from adapters.film.search import SearchConfig
from film_pip.planners.expert import ExpertPlanner


class SceneCache:
    """Each trajectory's scene map, built once from the ALFRED folder ``root``."""

    def __init__(self, root: Path, map_size: int = 48):
        self.root, self.map_size = root, map_size
        self._scenes: dict[str, SceneMap] = {}

    def __call__(self, episode: AlfredEpisode) -> SceneMap:
        key = episode.trajectory_key
        if key not in self._scenes:
            traj = load_trajectory(self.root / "json_2.1.0" / key / "traj_data.json", episode.split)
            self._scenes[key] = build_scene(traj, load_floor_plan(traj.floor_plan, self.root), self.map_size)
        return self._scenes[key]


def first_episodes(n: int, alfred_root: str | None = None, split: str = "valid_unseen") -> list[AlfredEpisode]:
    """The first n navigation episodes of ``split``."""
    out: list[AlfredEpisode] = []
    for traj in iter_trajectories(split, alfred_root):
        if not isinstance(traj, AlfredDataError):
            out += [e for e in build_episodes(traj) if not isinstance(e, EpisodeError)]
        if len(out) >= n:
            break
    return out[:n]


def episode_info(episode: AlfredEpisode, categories: list[str], read_next: bool = False) -> dict:
    """What FILM's agent knows at a subgoal's start, as the slot's ``reset`` receives it. The description
    of the step after the walk is always there as ``next_step`` (the slot's instance grounding reads it);
    ``read_next`` also hands it to the backend's text as ``next_instruction`` (``world.next_step_instruction``)."""
    info = {"instruction": episode.instruction, "task_desc": episode.task_desc, "next_step": episode.next_instruction,
            "categories": categories, "goal_type": episode.target.type}
    if read_next:
        info["next_instruction"] = episode.next_instruction
    return info


def play_episode(task: AlfredNavTask, planner, search: SearchConfig, arrival: ArrivalConfig,
                 record: list | None = None, read_next: bool = False) -> tuple[AlfredNavTask, dict]:
    """Play ``task`` to its end; ``record`` (a list) receives each step's (planner_inputs, action id).
    ``planner.type=expert`` replays the episode's expert actions and then stops (the upper bound)."""
    from adapters.film.planner import FILMPlanner

    episode = task.episode
    seen = FirstSeen(task)
    if isinstance(planner, ExpertPlanner):
        for action in episode.expert_actions[: episode.max_steps - 1]:
            seen.step(action)
        if not task.done:
            seen.step("Stop")
        return task, {"replans": 0, "denoiser_calls": 0, "planning_seconds": 0.0, "repairs": 0,
                      "first_seen_step": seen.step_index}
    slot = planner if isinstance(planner, FILMPlanner) else FILMPlanner(planner, search, arrival)
    categories = task.scene.object_types()
    slot.reset(episode_info(episode, categories, read_next))
    while not task.done:
        inputs = task.planner_inputs(categories)
        action = slot.plan(inputs)
        if record is not None:
            record.append((inputs, int(action)))
        seen.step(ACTION_NAMES[int(action)])
    return task, {**slot.stats, "first_seen_step": seen.step_index}


class FirstSeen:
    """Steps ``task`` and notes the step after which the target's type was first on the agent's map:
    0 when it is in view at the start, None while it has never been."""

    def __init__(self, task: AlfredNavTask):
        self.task = task
        self.step_index: int | None = 0 if task.target_found() else None

    def step(self, action: str) -> None:
        self.task.step(action)
        if self.step_index is None and self.task.target_found():
            self.step_index = self.task.steps


def result_lines(play, ep: AlfredEpisode) -> tuple[dict, dict]:
    """One episode's result line and metrics line, from ``play(ep) -> (task, stats)``."""
    try:
        task, stats = play(ep)
    except (AlfredDataError, OSError) as err:
        raise EpisodeError(str(err)) from None
    result = {"id": ep.id, "success": task.success, "actions": task.actions,
              "poses": [p.as_dict() for p in task.poses], "steps": task.steps, "collisions": task.collisions}
    return result, {"id": ep.id, "expert_steps": len(ep.expert_actions) + 1,
                    "final_distance_m": round(task.distance_to_target(), 3),
                    "collisions_known": task.known_collisions, **stats}
