"""The expert's episodes as an offline-RL dataset (d3rlpy's ``MDPDataset``), for the Table 2 baselines.

A world that can export hands over ``expert_rollouts(data)``: for each expert episode, the planner's view
(``PlanRequest``) at each state and the move the expert made there, ending with the move that enters the
target. Off-path rollouts start where a few random moves left the agent, as PIP's off-path states do.
- observation: ``grid_observation`` (film_pip/planners/grid_encoder.py), or what ``observe`` makes of the
  request (the text row's pair: labels and the instruction's sentence embedding, a d3rlpy tuple observation);
- action: the move's id (0 up, 1 down, 2 left, 3 right), or, for the continuous-action algorithms, the
  move's unit direction (row, col), which ``nearest_move`` decodes;
- reward: 1 on the move that enters the target, ``step_reward`` on every other; that move is terminal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from film_pip.planners.grid_encoder import MOVE_DIRECTIONS, grid_observation  # first: it imports d3rlpy quietly
from d3rlpy.constants import ActionSpace  # noqa: E402
from d3rlpy.dataset import InfiniteBuffer, MDPDataset, ReplayBuffer  # noqa: E402
from film_pip.types import PlanRequest

Rollout = list[tuple[PlanRequest, int]]


def expert_dataset(rollouts: Iterable[Rollout], vocabulary: list[str], continuous: bool = False,
                   step_reward: float = -0.01,
                   observe: Callable[[PlanRequest], np.ndarray | list[np.ndarray]] | None = None) -> MDPDataset:
    observe = observe or (lambda request: grid_observation(request, vocabulary))
    obs, actions, rewards, terminals = [], [], [], []
    for rollout in rollouts:
        if not rollout:
            continue
        for k, (request, action) in enumerate(rollout):
            last = k == len(rollout) - 1
            obs.append(observe(request))
            actions.append(action)
            rewards.append(1.0 if last else step_reward)
            terminals.append(1.0 if last else 0.0)
    if not obs:
        raise ValueError("the world gave no expert rollout to export")
    moves = np.asarray(actions, dtype=np.int64)
    parts = obs[0] if isinstance(obs[0], list) else None
    return MDPDataset(
        observations=np.stack(obs) if parts is None else [np.stack([o[i] for o in obs]) for i in range(len(parts))],
        actions=MOVE_DIRECTIONS[moves] if continuous else moves,
        rewards=np.asarray(rewards, dtype=np.float32),
        terminals=np.asarray(terminals, dtype=np.float32),
        action_space=ActionSpace.CONTINUOUS if continuous else ActionSpace.DISCRETE,
        action_size=2 if continuous else 4,
    )


def save_dataset(dataset: ReplayBuffer, path: str | Path) -> None:
    """d3rlpy's own HDF5 file, written to a side name and renamed, so a kill leaves no half file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w+b") as f:
        dataset.dump(f)
    tmp.replace(path)


def load_dataset(path: str | Path) -> ReplayBuffer:
    with open(path, "rb") as f:
        return ReplayBuffer.load(f, InfiniteBuffer())
