"""Offline-RL baselines for pick-and-place worlds (the Kuka world's Table 3 CQL row):
``planner.type=pick_place_cql`` and ``pick_place_bc``, d3rlpy's DiscreteCQL and DiscreteBC.

A plan there is one move: a movable object onto another, or down on the table. The action is one of
``len(objects) * (len(objects) + 1)`` ids, ``pick * (len(objects) + 1) + place`` (``place ==
len(objects)``: the table), over the world's ``pick_place_objects()``. The observation is a
(1 + MAX_TOKENS, H, W) uint8 array:
- channel 0: each cell's label as an id into the vocabulary, plus one (0: unknown);
- channels 1..: the instruction's words (the one-hot constraint tokens), each an id in every cell.
The encoder embeds both through one table; "strong" pools the convolutions' features over each object's
cells (which object is where, and whether it is in sight), "paper" flattens them (the paper's appendix:
2 convolutions of 16 channels, 2 fully connected layers of 40).

The plan painted: the path channel on the picked object's cells, the goal channel on the place object's
cells, or, for the table, on the free cells nearest the picked object that keep ``table_clearance`` cells
from every other object. The world's psi reads the move from that paint, as it reads PIP's.
Training: ``film-pip train`` (film_pip/offline_training.py), from the world's ``pick_place_rollouts``.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar, Iterable, Literal

import numpy as np
import torch
from pydantic import Field
from scipy.ndimage import distance_transform_edt

from film_pip.planners.grid_encoder import _mlp  # first: it imports d3rlpy quietly
from d3rlpy.constants import ActionSpace  # noqa: E402
from d3rlpy.dataset import MDPDataset  # noqa: E402
from d3rlpy.models.encoders import EncoderFactory, register_encoder_factory  # noqa: E402
from d3rlpy.models.torch import Encoder  # noqa: E402

from film_pip.models.modeling_pick_place import PickPlaceTrunk  # noqa: E402
from film_pip.planners.base import required_checkpoint  # noqa: E402
from film_pip.planners.offline_rl import (OfflineRLConfig, OfflineRLPlanner, discrete_bc_config,  # noqa: E402
                                          discrete_cql_config, load_algorithm)
from film_pip.types import Plan, PlanRequest  # noqa: E402

MAX_TOKENS = 4
SIZES = {
    "paper": {"embed_dim": 4, "conv_channels": [16, 16], "fc": [40, 40], "object_pool": False},
    "strong": {"embed_dim": 16, "conv_channels": [32, 32, 32], "fc": [256, 256], "object_pool": True},
}
# a rollout: (the planner's view, the object picked, where it goes: an object, or None for the table)
PickPlaceRollout = list[tuple[PlanRequest, str, "str | None"]]


def pick_place_observation(request: PlanRequest, vocabulary: list[str]) -> np.ndarray:
    index = {name: i + 1 for i, name in enumerate(vocabulary)}
    if len(index) > 254:
        raise ValueError(f"a pick-and-place observation holds at most 254 labels; the vocabulary has {len(index)}")
    words = request.instruction.split()
    unknown = [w for w in words if w not in index]
    if unknown or len(words) > MAX_TOKENS:
        raise ValueError(f"pick-and-place baselines read up to {MAX_TOKENS} one-hot constraint tokens of the "
                         f"vocabulary; the instruction {request.instruction!r} has "
                         f"{f'unknown words {unknown}' if unknown else f'{len(words)} words'}")
    lookup = np.array([index.get(name, 0) for name in request.label_names], dtype=np.uint8)
    obs = np.zeros((1 + MAX_TOKENS, *request.shape), dtype=np.uint8)
    obs[0] = lookup[request.labels]
    for k, w in enumerate(words):
        obs[1 + k] = index[w]
    return obs


def action_id(objects: list[str], pick: str, place: str | None) -> int:
    return objects.index(pick) * (len(objects) + 1) + (len(objects) if place is None else objects.index(place))


def action_move(objects: list[str], action: int) -> tuple[str, str | None]:
    pick, place = divmod(int(action), len(objects) + 1)
    return objects[pick], (None if place == len(objects) else objects[place])


def pick_place_dataset(rollouts: Iterable[PickPlaceRollout], vocabulary: list[str], objects: list[str],
                       step_reward: float = -0.01) -> MDPDataset:
    """Every move of every rollout; reward 1 on a rollout's last move (the one that meets the instruction,
    terminal), ``step_reward`` on the others."""
    obs, actions, rewards, terminals = [], [], [], []
    for rollout in rollouts:
        for k, (request, pick, place) in enumerate(rollout):
            last = k == len(rollout) - 1
            obs.append(pick_place_observation(request, vocabulary))
            actions.append(action_id(objects, pick, place))
            rewards.append(1.0 if last else step_reward)
            terminals.append(1.0 if last else 0.0)
    if not obs:
        raise ValueError("the world gave no pick-and-place rollout to export")
    return MDPDataset(observations=np.stack(obs), actions=np.asarray(actions, dtype=np.int64),
                      rewards=np.asarray(rewards, dtype=np.float32),
                      terminals=np.asarray(terminals, dtype=np.float32), action_space=ActionSpace.DISCRETE,
                      action_size=len(objects) * (len(objects) + 1))


def pick_place_extras(world: Any) -> dict:
    """What a pick-and-place planner keeps of the world beside its vocabulary: the objects it moves."""
    return {"objects": list(world.pick_place_objects())}


class PickPlaceEncoder(Encoder):
    def __init__(self, shape, vocabulary_size: int, object_ids: list[int], embed_dim: int,
                 conv_channels: list[int], fc: list[int], object_pool: bool):
        super().__init__()
        _, h, w = shape
        self.trunk = PickPlaceTrunk(h, w, vocabulary_size, object_ids, embed_dim, conv_channels, object_pool)
        self.fc = _mlp([self.trunk.features, *fc])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc(self.trunk(x))


@dataclass()
class PickPlaceEncoderFactory(EncoderFactory):
    """Label and word ids embedded in ``embed_dim`` (one table), the words' sum beside every cell, 3 x 3
    convolutions of ``conv_channels``, then either each object's pooled features (``object_pool``, with
    the objects' ids ``object_ids``) or the flattened grid, into fully connected layers of ``fc``."""

    vocabulary_size: int = 32
    object_ids: list[int] = field(default_factory=list)
    embed_dim: int = 8
    conv_channels: list[int] = field(default_factory=lambda: [16, 16])
    fc: list[int] = field(default_factory=lambda: [40, 40])
    object_pool: bool = False

    def create(self, observation_shape) -> PickPlaceEncoder:
        return PickPlaceEncoder(tuple(observation_shape), self.vocabulary_size, list(self.object_ids),
                                self.embed_dim, list(self.conv_channels), list(self.fc), self.object_pool)

    def create_with_action(self, observation_shape, action_size: int, discrete_action: bool = False):
        raise ValueError("the pick-and-place encoder serves discrete-action algorithms (BC, CQL) only")

    @staticmethod
    def get_type() -> str:
        return "film_pip_pick_place"


register_encoder_factory(PickPlaceEncoderFactory)


def _encoder(size: str, vocabulary: list[str], objects: list[str]) -> PickPlaceEncoderFactory:
    return PickPlaceEncoderFactory(vocabulary_size=len(vocabulary),
                                   object_ids=[vocabulary.index(o) + 1 for o in objects], **SIZES[size])


def table_paint(labels: np.ndarray, object_ids: list[int], pick_id: int, clearance: int) -> np.ndarray:
    """Paint over the free cells, highest nearest the picked object, zero within ``clearance`` cells of any
    other object (and on every object)."""
    occupied = np.isin(labels, object_ids)
    others = occupied & (labels != pick_id)
    near_others = distance_transform_edt(~others) < clearance if others.any() else np.zeros_like(others)
    picked = labels == pick_id
    dist = distance_transform_edt(~picked) if picked.any() else np.zeros(labels.shape)
    paint = 1.0 / (1.0 + dist)
    paint[occupied | near_others] = 0.0
    return paint.astype(np.float32)


def paint_move(request: PlanRequest, objects: list[str], pick: str, place: str | None, clearance: int) -> Plan:
    """The move as PIP paints one: the path on the picked object's cells, the goal on the place's (the table:
    ``table_paint``)."""
    ids = {name: i for i, name in enumerate(request.label_names)}
    pick_id = ids.get(pick, -1)
    path = (request.labels == pick_id).astype(np.float32)
    if place is None:
        goal = table_paint(request.labels, [ids[o] for o in objects if o in ids], pick_id, clearance)
    else:
        goal = (request.labels == ids.get(place, -1)).astype(np.float32)
    return Plan(path_map=path, goal_map=goal, waypoints=[], actions=[], denoiser_calls=1)


class PickPlacePlanner(OfflineRLPlanner):
    """A d3rlpy discrete algorithm over pick-and-place moves; subclasses name the algorithm."""

    capability: ClassVar[str] = "pick_place_rollouts"

    def __init__(self, config: OfflineRLConfig, algo: Any | None = None, vocabulary: list[str] | None = None,
                 objects: list[str] | None = None, **_: object):
        if algo is None:
            path = required_checkpoint(config, "pick-and-place baseline")
            algo, vocabulary = load_algorithm(path, config.device)
            objects = json.loads((path / "planner_config.json").read_text())["objects"]
        super().__init__(config, algo=algo, vocabulary=vocabulary)
        self.objects = list(objects or [])

    @classmethod
    def world_extras(cls, world: Any) -> dict:
        return pick_place_extras(world)

    @classmethod
    def export(cls, world: Any, cfg: Any, log) -> MDPDataset:
        return pick_place_dataset(world.pick_place_rollouts(cfg.data, log=log), world.vocabulary(),
                                  list(world.pick_place_objects()), cfg.planner.step_reward)

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        started = time.perf_counter()
        obs = np.stack([pick_place_observation(r, self.vocabulary) for r in requests])
        actions = np.asarray(self.algo.predict(obs), dtype=np.int64)
        seconds = (time.perf_counter() - started) / max(1, len(requests))
        return [self._paint(r, *action_move(self.objects, a), seconds) for r, a in zip(requests, actions)]

    def _paint(self, request: PlanRequest, pick: str, place: str | None, seconds: float) -> Plan:
        plan = paint_move(request, self.objects, pick, place, self.config.table_clearance)
        plan.seconds = seconds
        return plan


class PickPlaceConfig(OfflineRLConfig):
    table_clearance: int = Field(3, ge=0, description="cells kept free around other objects when a move "
                                 "sets its object down on the table")


class PickPlaceBCPlanner(PickPlacePlanner):
    class Config(PickPlaceConfig):
        type: Literal["pick_place_bc"] = "pick_place_bc"

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, objects=()):
        return discrete_bc_config(batch_size, learning_rate, 0.0, _encoder(config.size, vocabulary, list(objects)))


class PickPlaceCQLPlanner(PickPlacePlanner):
    class Config(PickPlaceConfig):
        type: Literal["pick_place_cql"] = "pick_place_cql"
        alpha: float = Field(1.0, ge=0, description="the conservative penalty's weight")

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, objects=()):
        return discrete_cql_config(config, batch_size, learning_rate, _encoder(config.size, vocabulary, list(objects)))
