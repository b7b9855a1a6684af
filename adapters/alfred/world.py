"""ALFRED navigation at map level (docs/worlds.md) as a film-pip world: episodes, play and scoring.

Every backend plays through the FILM planner slot (``adapters.film.FILMPlanner``): the world
renders FILM's ``planner_inputs`` from what the agent has seen, the slot answers a FILM action id.
``planner.type=expert`` replays the episode's expert actions and then stops (the upper bound).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from adapters.alfred import commands
from adapters.alfred.data import AlfredDataError, iter_trajectories, resolve_root
from adapters.alfred.episodes import AlfredEpisode, EpisodeError, build_episodes, episode_line, read_episodes
from adapters.alfred.play import SceneCache, first_episodes, play_episode, result_lines
from adapters.alfred.summary import summarize
from adapters.alfred.scene import SceneMap
from adapters.alfred.visibility import view_of
from adapters.alfred.task import SUCCESS_RADIUS_M, AlfredNavTask
from adapters.alfred.training import training_set
from adapters.film.arrival import ArrivalConfig
from adapters.film.search import SearchConfig
from film_pip.config import TypedConfig
from film_pip.episode_files import evaluate_episodes
from film_pip.world import World
from film_pip.planners.expert import ExpertPlanner


class AlfredNavWorldConfig(TypedConfig):
    type: Literal["alfred_nav"] = "alfred_nav"
    alfred_root: str | None = Field(None, description="ALFRED data folder; null = $FILM_PIP_ALFRED_ROOT, "
                                         "else shared/alfred next to the checkout's folder")
    observability: Literal["full", "partial"] = "partial"
    visibility: Literal["camera", "ray"] = Field(
        "camera", description="partial: what a pose sees. camera = FILM's camera (camera_height_m up, "
                              "camera_pitch_deg down, a square image fov_degrees wide) over what stands on each "
                              "cell (walls, counter-height furniture, objects), as the replica renders it; ray = "
                              "a flat ray test that sees see_into_m into non-free space")
    train_visibility: Literal["camera", "ray"] = Field(
        "ray", description="training: the view that partial-observability training canvases are drawn with "
                           "(the shipped alfred-nav checkpoints were trained on ray)")
    fov_degrees: float = Field(60.0, gt=0, le=360)
    view_range_m: float = Field(5.0, gt=0, description="camera: depth along the optical axis; ray: distance")
    see_into_m: float = Field(1.0, ge=0, description="ray: non-free space is seen into this deep; deeper occludes")
    camera_height_m: float = Field(1.55, gt=0)
    camera_pitch_deg: float = Field(45.0, ge=0, le=90, description="camera: tilt below the horizon")
    map_size: int = Field(48, ge=16, description="canvas cells of 25 cm")
    goal_sigma: float = Field(2.0, ge=0, description="training: goal belief blob width while the target is unseen")
    goal_at: Literal["stand", "object"] = Field(
        "stand", description="training: the goal channel marks where the expert stops (stand) or the target "
                             "object itself (object); saved with the checkpoint, psi reads it")
    train_full_fraction: float = Field(0.25, ge=0, le=1, description="training: share of episodes seen under full "
                                       "observability, so that one checkpoint serves both settings")
    train_multi_instance_states: int = Field(
        0, ge=0, description="training: extra states drawn from each episode whose target's type has several "
                             "instances in the scene (the instance choice is where the full-map runs fail)")
    canvas_frame: Literal["map", "agent", "instruction"] = Field(
        "map", description="training: canvases as the map lies (map), or turned so that the agent faces up "
                           "as it does now (agent) or as it did when the instruction was given (instruction), "
                           "where the instruction's left and right are always one side; saved with the "
                           "checkpoint, the PIP planner turns its canvases the same way")
    next_step_instruction: bool = Field(
        False, description="the planner also reads the description of the step after the walk (what the "
                           "agent will act on, and where): ALFRED gives the agent every step's description at "
                           "the start, and FILM's language module reads them all; training states read it too")
    holdout_floor_plans: list[str] = Field(
        default_factory=list, description="training: train-split floor plans (e.g. FloorPlan20) kept out of "
                                          "the training set, for eval_split: holdout")
    eval_split: Literal["valid_seen", "valid_unseen", "holdout"] = Field(
        "valid_seen", description="quick_eval's split; holdout = the train split's trajectories on "
                                  "holdout_floor_plans, to choose a step count without the valid splits")

    search: SearchConfig = Field(default_factory=SearchConfig,
                                 description="the FILM slot's search for a goal object not yet seen")
    arrival: ArrivalConfig = Field(default_factory=ArrivalConfig,
                                   description="the FILM slot's walk to the goal object once it is seen")

    @model_validator(mode="after")
    def _holdout_named(self):
        if self.eval_split == "holdout" and not self.holdout_floor_plans:
            raise ValueError("world.eval_split=holdout needs world.holdout_floor_plans")
        return self

    @model_validator(mode="after")
    def _arrival_within_success(self):
        for name in ("reach_m", "hedge_reach_m"):  # a stop farther than the success radius never counts
            value = getattr(self.arrival, name)
            if value is not None and value > SUCCESS_RADIUS_M:
                raise ValueError(f"world.arrival.{name}={value} is past ALFRED's {SUCCESS_RADIUS_M} m success radius")
        return self


class AlfredNavWorld(World):
    config_class = AlfredNavWorldConfig
    name = "alfred_nav"
    capabilities = frozenset({"training_set", "quick_eval"})

    @classmethod
    def commands(cls) -> list:
        return [("episodes", commands.episodes_command)]

    def reference_planner(self):
        return ExpertPlanner()

    def episode_line(self, episode: AlfredEpisode) -> str:
        return episode_line(episode)

    def example_episodes(self, n: int) -> list[AlfredEpisode]:
        """The first n episodes of the valid_unseen split."""
        return first_episodes(n, self.config.alfred_root)

    def __init__(self, config: AlfredNavWorldConfig | None = None):
        super().__init__(config)
        self.root = resolve_root(self.config.alfred_root)
        self._scenes = SceneCache(self.root, self.config.map_size)
        self._eval_episodes: list[AlfredEpisode] | None = None

    def read(self, path: str | Path):
        return read_episodes(path)

    def scene(self, episode: AlfredEpisode) -> SceneMap:
        return self._scenes(episode)

    def make_task(self, episode: AlfredEpisode) -> AlfredNavTask:
        return AlfredNavTask(episode, self.scene(episode), self.config.observability, view_of(self.config))

    def training_set(self, data, log=print):
        return training_set(self, data, log)

    def quick_eval(self, planner, n: int, seed: int, otf) -> dict:
        """SR on n random episodes of ``eval_split``, for learning curves."""
        import random
        import tempfile

        from adapters.alfred.data import floor_plan_of, trajectory_files

        if self._eval_episodes is None:  # read once; training calls this every eval_every steps
            held = self.config.eval_split == "holdout"
            split = "train" if held else self.config.eval_split
            files = trajectory_files(split, self.root)
            if held:
                files = [f for f in files if floor_plan_of(f) in self.config.holdout_floor_plans]
            self._eval_episodes = [e for t in iter_trajectories(split, self.root, files=files)
                                   if not isinstance(t, AlfredDataError)
                                   for e in build_episodes(t) if not isinstance(e, EpisodeError)]
        eps = list(self._eval_episodes)
        random.Random(seed).shuffle(eps)
        with tempfile.TemporaryDirectory() as tmp:
            s = self.evaluate(planner, eps[:n], output=Path(tmp) / "r.jsonl", progress=False, log=lambda _: None)
        return {"sr": round(s["sr"], 2), "plw_sr": round(s["plw_sr"], 2)}

    def play(self, planner, episode: AlfredEpisode, record: list | None = None) -> tuple[AlfredNavTask, dict]:
        """Play one episode; ``record`` (a list) receives each step's (planner_inputs, action id)."""
        return play_episode(self.make_task(episode), planner, self.config.search, self.config.arrival, record,
                            self.config.next_step_instruction)

    def evaluate(self, planner, items: Iterable[AlfredEpisode | EpisodeError], otf=None, *, output: str | Path,
                 progress: bool = True, log=None, **_: object) -> dict:
        """Play every episode, append one result line each (resumable), return and write the summary."""
        return evaluate_episodes(items, output, lambda ep: result_lines(lambda e: self.play(planner, e), ep),
                                 self.summarize, progress=progress, log=log)

    @staticmethod
    def summarize(results: Path, metrics: Path) -> dict:
        return summarize(results, metrics)
