"""Scenarios recorded from FILM's own planner (``tests/data/film_reference``), replayed through a planner
that acts on FILM's inputs: the check that ``film_exact`` is FILM's planner, action for action."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAP_CELLS = 240


@dataclass
class Replay:
    seed: int
    actions: list[int]  # the planner's, one per recorded pose
    film_actions: list[int]

    @property
    def first_difference(self) -> int | None:
        for t, (ours, film) in enumerate(zip(self.actions, self.film_actions)):
            if ours != film:
                return t
        return None


class FILMStyleReplay:
    """The improved FILM-style ``film_fmm`` behind the replay's interface (``act(inputs)``), to compare."""

    def __init__(self):
        from adapters.film.fmm_backend import FILMFMM

        self.inner = FILMFMM()

    def reset(self) -> None:
        self.inner.reset()

    def act(self, inputs: dict):
        from adapters.film.conventions import pose_to_cell

        cell, heading = pose_to_cell(inputs["pose_pred"])
        return self.inner.act(inputs, cell, heading)


def scenario_maps(record: dict) -> tuple[np.ndarray, np.ndarray]:
    """(map_pred, goal) of one recorded scenario, built as the recording's rules say."""
    obstacles = np.zeros((MAP_CELLS, MAP_CELLS), np.float32)
    b = int(record["border_cells"])
    obstacles[:b, :], obstacles[-b:, :], obstacles[:, :b], obstacles[:, -b:] = 1, 1, 1, 1
    for r, c, h, w in record["obstacle_rects_rc_hw"]:
        obstacles[r: r + h, c: c + w] = 1
    goal = np.zeros_like(obstacles)
    (gr, gc), half = record["goal_center_rc"], int(record["goal_halfwidth"])
    goal[gr - half: gr + half + 1, gc - half: gc + half + 1] = 1
    return obstacles, goal


def replay(planner, record: dict) -> Replay:
    """The planner's action at each of the recorded poses, after a fresh ``reset()``."""
    obstacles, goal = scenario_maps(record)
    planner.reset()
    actions = []
    for t, (x, y, o) in enumerate(record["film_poses_xyo"]):
        inputs = {"map_pred": obstacles, "exp_pred": np.ones_like(obstacles),
                  "pose_pred": np.array([x, y, o, 0, MAP_CELLS, 0, MAP_CELLS]), "goal": goal.copy(),
                  "found_goal": int(record["found_goal"]), "goal_spotted": int(record["found_goal"]),
                  "newly_goal_set": t == 0, "wait": 0, "list_of_actions_pointer": 0}
        action, _ = planner.act(inputs)
        actions.append(int(action))
    return Replay(int(record["seed"]), actions, [int(a) for a in record["film_actions"]])


def read_scenarios(path: str | Path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
