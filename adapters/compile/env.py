"""CompILE as a Gymnasium environment (ids ``film_pip/CompILE-MO1G-v0``, ``-P-MO2G-v0``)."""

from __future__ import annotations

import string
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from adapters.compile.episodes import Episode
from adapters.compile.generator import generate_episode
from adapters.compile.task import CompileTask

MAX_LABELS = 64


class CompileEnv(gym.Env):
    """Observation: the known label map (ids into ``info['label_names']``), the observed mask, the
    agent's cell and the instruction. Actions: 0 up, 1 down, 2 left, 3 right.

    Reward: 1 on reaching the target, -1 for a move into an obstacle or off the grid (the agent
    stays), and -0.01 per step otherwise.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, setting: str = "mo1g", size: int = 16, phrasings: str = "canonical",
                 render_mode: str | None = None, mark_visited: bool = False):
        self.setting, self.size, self.phrasings = setting, (size, size), phrasings
        self.mark_visited = mark_visited
        self.render_mode = render_mode
        self.observation_space = spaces.Dict({
            "labels": spaces.Box(0, MAX_LABELS - 1, shape=self.size, dtype=np.int64),
            "observed": spaces.MultiBinary(list(self.size)),
            "agent": spaces.Box(0, size - 1, shape=(2,), dtype=np.int64),
            "instruction": spaces.Text(max_length=256, charset=string.printable),
        })
        self.action_space = spaces.Discrete(4)
        self.task: CompileTask | None = None

    def _obs(self) -> dict[str, Any]:
        assert self.task is not None
        return {
            "labels": self.task.labels().astype(np.int64),
            "observed": self.task.observed.astype(np.int8),
            "agent": np.asarray(self.task.agent, dtype=np.int64),
            "instruction": self.task.episode.instruction,
        }

    def _info(self) -> dict[str, Any]:
        assert self.task is not None
        return {"label_names": self.task.label_names, "episode_id": self.task.episode.id,
                "collisions": self.task.collisions, "success": self.task.success}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode = (options or {}).get("episode")
        if episode is None:
            index = int(self.np_random.integers(1, 10**6))
            episode = generate_episode(self.setting, self.np_random, index, size=self.size,
                                       phrasings=self.phrasings)
        elif not isinstance(episode, Episode):
            episode = Episode.model_validate(episode)
        self.task = CompileTask(episode, mark_visited=self.mark_visited)
        return self._obs(), self._info()

    def step(self, action):
        if self.task is None:
            raise RuntimeError("call reset() before step()")
        before = self.task.collisions
        self.task.step(int(action))
        if self.task.collisions > before:
            reward = -1.0
        elif self.task.terminated:
            reward = 1.0
        else:
            reward = -0.01
        return self._obs(), reward, self.task.terminated, self.task.truncated, self._info()

    def render(self):
        if self.render_mode != "rgb_array" or self.task is None:
            return None
        from film_pip.viz import label_colour

        labels = self.task.labels()
        rgb = np.array([[label_colour(self.task.label_names[i]) for i in row] for row in labels])
        return np.kron((rgb * 255).astype(np.uint8), np.ones((8, 8, 1), dtype=np.uint8))


def register_envs() -> None:
    # each id shows the canvas its shipped planner was trained on
    for env_id, setting, trail in (("film_pip/CompILE-MO1G-v0", "mo1g", False),
                                   ("film_pip/CompILE-P-MO2G-v0", "p-mo2g", True)):
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=CompileEnv, kwargs={"setting": setting, "mark_visited": trail},
                         max_episode_steps=None)
