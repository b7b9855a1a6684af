"""The Kuka world as a Gymnasium environment (id ``film_pip/Kuka-v0``).

One step is one pick-and-place: the action is (pick row, pick column, place row, place column) on
the 24 x 24 canvas, which psi turns into IK waypoints and the physics plays out. The observation
holds the cube centres (red, green, blue, yellow; metres, robot-base frame) and the sentences the
planner sees. Reward: the change in satisfied constraints.
"""

from __future__ import annotations

import string
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from adapters.kuka.canvas import SIZE
from adapters.kuka.episodes import COLOURS, KukaEpisode, generate_episode
from adapters.kuka.sim import KukaScene
from adapters.kuka.task import KukaTask


class KukaEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, task: str = "stack", mode: str = "multi", instructions: str = "simple",
                 render_mode: str | None = None):
        self.task_kind, self.mode, self.instructions = task, mode, instructions
        self.render_mode = render_mode
        self.observation_space = spaces.Dict({
            "blocks": spaces.Box(-2.0, 2.0, shape=(len(COLOURS), 3), dtype=np.float32),
            "instructions": spaces.Text(max_length=1024, charset=string.printable),
        })
        self.action_space = spaces.MultiDiscrete([SIZE, SIZE, SIZE, SIZE])
        self.scene: KukaScene | None = None
        self.task: KukaTask | None = None

    def _obs(self) -> dict[str, Any]:
        assert self.task is not None
        blocks = self.task.blocks()
        arr = np.array([blocks.get(c, (0.0, 0.0, 0.0)) for c in COLOURS], dtype=np.float32)
        return {"blocks": np.clip(arr, -2.0, 2.0), "instructions": " ".join(self.task.visible_instructions())}

    def _info(self) -> dict[str, Any]:
        assert self.task is not None
        return {"episode_id": self.task.episode.id, "satisfied": self.task.satisfied, "total": self.task.total}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode: KukaEpisode | None = (options or {}).get("episode")
        if episode is None:
            episode = generate_episode(self.task_kind, self.mode, int(self.np_random.integers(0, 10**6)), 0,
                                       self.instructions)
        if self.scene is None:
            self.scene = KukaScene()
        self.task = KukaTask(episode, self.scene)
        return self._obs(), self._info()

    def step(self, action):
        assert self.task is not None, "call reset() first"
        a = np.asarray(action, dtype=np.int64).ravel()
        before = self.task.satisfied
        self.task.move((int(a[0]), int(a[1])), (int(a[2]), int(a[3])))
        after = self.task.satisfied
        terminated = after == self.task.total
        truncated = not terminated and len(self.task.moves) >= self.task.max_moves
        return self._obs(), float(after - before), terminated, truncated, self._info()

    def render(self):
        if self.render_mode != "rgb_array" or self.scene is None:
            return None
        return self.scene.render()

    def close(self) -> None:
        if self.scene is not None:
            self.scene.close()
            self.scene = None


def register_envs() -> None:
    if "film_pip/Kuka-v0" not in gym.registry:
        gym.register("film_pip/Kuka-v0", entry_point=KukaEnv, max_episode_steps=None)
