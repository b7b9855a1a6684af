"""The paper's Table 2 offline-RL baselines through d3rlpy, each a planner: ``planner.type=bc|cql|td3bc|iql|dt``.

A baseline is a policy, not a painter: each call answers the next move from the grid observation
(film_pip/planners/grid_encoder.py), and the on-the-fly loop asks again after it (so a move into a known
obstacle is refused and counted, as for every planner). BC and CQL use d3rlpy's discrete variants
(DiscreteBC, DiscreteCQL, DiscreteDecisionTransformer); TD3+BC and IQL are continuous-action in d3rlpy, so they act in the 2-D
direction of the move, decoded to the nearest of the four moves. Training: film_pip/offline_training.py.

Sizes (``planner.size``): "paper", the paper's appendix (2 convolutions of 16 channels, 2 fully connected
layers of 40, lr 1e-3, gamma 0.99, tau 0.001); "strong", larger and told per cell where the named
objects are (``target_match``), within the CPU budget.
``planner.instruction``: "ids" (the RL rows: the target's and reference's ids) or "text" (the text row: the
sentence embedding of the instruction by the experiment's frozen ``text_encoder``, PIP's; see
film_pip/planners/grid_encoder.py). A text checkpoint records its encoder.
A checkpoint folder holds ``planner_config.json`` (d3rlpy's own serialized config and film-pip's fields)
and ``model.safetensors`` (the networks, fp16).
"""

from __future__ import annotations

import json
import time
from abc import abstractmethod
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import torch
from pydantic import Field
from safetensors.torch import load_file, save_file

from film_pip.config import TypedConfig
from film_pip.grid import step_cell
from film_pip.planners.base import CheckpointMismatchError, Planner, required_checkpoint
from film_pip.planners.grid_encoder import GridIdEncoderFactory, GridObservation, nearest_move
from film_pip.text_encoders import build_text_encoder
from film_pip.types import AGENT, Plan, PlanRequest

SIZES = {
    "paper": {"embed_dim": 4, "conv_channels": [16, 16], "fc": [40, 40]},
    "strong": {"embed_dim": 16, "conv_channels": [32, 32, 32, 32, 32], "fc": [256, 256], "target_match": True,
               "neighbour_scores": True},
}


class OfflineRLConfig(TypedConfig):
    checkpoint: str | None = Field(None, description="a checkpoint folder, or builtin:NAME for a shipped one")
    size: Literal["paper", "strong"] = Field("strong", description="the network: the paper's or the strong one")
    gamma: float = Field(0.99, gt=0, le=1)
    tau: float = Field(0.001, gt=0, le=1, description="target network update rate (DiscreteCQL: every "
                       "round(1 / tau) steps, its hard update)")
    step_reward: float = Field(-0.01, description="the reward of a move that does not enter the target")
    instruction: Literal["ids", "text"] = Field("ids", description="the instruction as the named objects' ids, "
                                                "or as the frozen text encoder's sentence embedding")
    device: str = "cpu"


def run_observation(config: Any, text_encoder: Any, vocabulary: list[str]) -> GridObservation:
    """A training run's observation: with ``planner.instruction: text``, its text encoder built once (the
    export, the learning curve's planners and the checkpoint's record share it)."""
    text = getattr(config, "instruction", "ids") == "text"
    return GridObservation(vocabulary, build_text_encoder(text_encoder) if text else None)


def _encoder(size: str, vocabulary: list[str], text_dim: int = 0) -> GridIdEncoderFactory:
    agent = vocabulary.index(AGENT) + 1 if AGENT in vocabulary else 0
    return GridIdEncoderFactory(vocabulary_size=len(vocabulary), agent_id=agent, text_dim=text_dim, **SIZES[size])


def _actor_critic(config: OfflineRLConfig, vocabulary: list[str], batch_size: int, learning_rate: float,
                  text_dim: int = 0) -> dict:
    """What d3rlpy's continuous actor-critic algorithms (TD3+BC, IQL) share here: one grid encoder each."""
    enc = _encoder(config.size, vocabulary, text_dim)
    return {"batch_size": batch_size, "actor_learning_rate": learning_rate, "critic_learning_rate": learning_rate,
            "gamma": config.gamma, "tau": config.tau, "actor_encoder_factory": enc, "critic_encoder_factory": enc}


def discrete_bc_config(batch_size: int, learning_rate: float, beta: float, encoder: Any) -> Any:
    """d3rlpy's DiscreteBC over ``encoder``; ``beta`` its logit penalty (0: plain cross-entropy)."""
    from d3rlpy.algos import DiscreteBCConfig

    return DiscreteBCConfig(batch_size=batch_size, learning_rate=learning_rate, beta=beta, encoder_factory=encoder)


def discrete_cql_config(config: Any, batch_size: int, learning_rate: float, encoder: Any) -> Any:
    """d3rlpy's DiscreteCQL over ``encoder``, with the target network replaced every round(1 / tau) steps."""
    from d3rlpy.algos import DiscreteCQLConfig

    return DiscreteCQLConfig(batch_size=batch_size, learning_rate=learning_rate, gamma=config.gamma,
                             alpha=config.alpha, target_update_interval=max(1, round(1 / config.tau)),
                             encoder_factory=encoder)


class OfflineRLPlanner(Planner):
    """A d3rlpy algorithm behind the planner slot; subclasses name the algorithm."""

    continuous: ClassVar[bool] = False
    # film-pip train hands these to d3rlpy (film_pip/offline_training.py), not to the PIP trainer
    trainer: ClassVar[str] = "d3rlpy"
    capability: ClassVar[str] = "expert_rollouts"  # what the world must offer for film-pip train

    def __init__(self, config: OfflineRLConfig, algo: Any | None = None, vocabulary: list[str] | None = None,
                 observe: GridObservation | None = None, **_: object):
        super().__init__(config)
        source = "the run's"
        if algo is None:
            path = required_checkpoint(config, "baseline")
            algo, vocabulary = load_algorithm(path, config.device)
            spec = json.loads((path / "planner_config.json").read_text()).get("text_encoder")
            observe = GridObservation(vocabulary, build_text_encoder(spec) if spec else None)
            source = str(path)
        self.algo, self.vocabulary = algo, list(vocabulary or [])
        self.observe = observe or GridObservation(self.vocabulary)
        reads = "text" if self.observe.text_encoder is not None else "ids"
        if reads != config.instruction:
            raise CheckpointMismatchError(f"{source} checkpoint reads the instruction as {reads}; "
                                          f"planner.instruction={config.instruction} does not match it")

    @classmethod
    @abstractmethod
    def algorithm_config(cls, config: OfflineRLConfig, vocabulary: list[str], batch_size: int,
                         learning_rate: float, text_dim: int = 0, **extras: Any) -> Any:
        """The d3rlpy algorithm's config (``.create(device)`` builds it); ``text_dim`` for the text row."""

    @classmethod
    def world_extras(cls, world: Any) -> dict:
        """What the planner needs from the world beside its vocabulary (saved in its checkpoint)."""
        return {}

    def plan(self, request: PlanRequest) -> Plan:
        return self.plan_batch([request])[0]

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        started = time.perf_counter()
        out = self.algo.predict(self.observe.batch(requests))
        moves = nearest_move(out) if self.continuous else np.asarray(out, dtype=np.int64)
        return self._move_plans(requests, moves.tolist(), (time.perf_counter() - started) / max(1, len(requests)))

    @staticmethod
    def _move_plans(requests: list[PlanRequest], moves: list[int], seconds: float) -> list[Plan]:
        plans = []
        for request, move in zip(requests, moves):
            nxt = step_cell(request.agent, int(move))
            path = np.zeros(request.shape, dtype=np.float32)
            path[request.agent] = 1.0
            if 0 <= nxt[0] < request.shape[0] and 0 <= nxt[1] < request.shape[1]:
                path[nxt] = 1.0
            plans.append(Plan(path_map=path, goal_map=None, waypoints=[request.agent, nxt], actions=[int(move)],
                              denoiser_calls=1, seconds=seconds))
        return plans


class BCPlanner(OfflineRLPlanner):
    class Config(OfflineRLConfig):
        type: Literal["bc"] = "bc"
        # d3rlpy 2.8's DiscreteBC squares the policy's normalised log-probabilities for this penalty, so its
        # default 0.5 holds the policy at uniform: on the MO1G data the imitation loss stayed at ln 4 for
        # 1000 steps (NOTES). 0 is the plain cross-entropy of behaviour cloning.
        beta: float = Field(0.0, ge=0, description="d3rlpy DiscreteBC's logit penalty (0: plain cross-entropy)")

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, text_dim=0, **_):
        return discrete_bc_config(batch_size, learning_rate, config.beta, _encoder(config.size, vocabulary, text_dim))


class CQLPlanner(OfflineRLPlanner):
    class Config(OfflineRLConfig):
        type: Literal["cql"] = "cql"
        alpha: float = Field(1.0, ge=0, description="the conservative penalty's weight")

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, text_dim=0, **_):
        return discrete_cql_config(config, batch_size, learning_rate, _encoder(config.size, vocabulary, text_dim))


class TD3PlusBCPlanner(OfflineRLPlanner):
    continuous = True

    class Config(OfflineRLConfig):
        type: Literal["td3bc"] = "td3bc"
        alpha: float = Field(2.5, gt=0, description="TD3+BC's weight of the Q term against the BC term")

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, text_dim=0, **_):
        from d3rlpy.algos import TD3PlusBCConfig

        return TD3PlusBCConfig(alpha=config.alpha,
                               **_actor_critic(config, vocabulary, batch_size, learning_rate, text_dim))


class IQLPlanner(OfflineRLPlanner):
    continuous = True

    class Config(OfflineRLConfig):
        type: Literal["iql"] = "iql"
        expectile: float = Field(0.7, gt=0, lt=1)
        weight_temp: float = Field(3.0, gt=0)

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, text_dim=0, **_):
        from d3rlpy.algos import IQLConfig

        common = _actor_critic(config, vocabulary, batch_size, learning_rate, text_dim)
        return IQLConfig(expectile=config.expectile, weight_temp=config.weight_temp,
                         value_encoder_factory=common["critic_encoder_factory"], **common)


class DTPlanner(OfflineRLPlanner):
    """d3rlpy's DiscreteDecisionTransformer: it reads the episode so far (observations, moves, returns to
    go), which each plan carries to the next as its ``memory``; the configs keep ``previous`` unbroken
    (``onthefly.cold_on_target_seen: false``). Its moves are the most likely ones (greedy)."""

    class Config(OfflineRLConfig):
        type: Literal["dt"] = "dt"
        target_return: float = Field(1.0, description="the return asked for at the first step")
        context_size: int = Field(20, ge=1)
        num_layers: int = Field(2, ge=1)
        num_heads: int = Field(4, ge=1)
        max_timestep: int = Field(128, ge=1)

    config_class = Config

    @classmethod
    def algorithm_config(cls, config, vocabulary, batch_size, learning_rate, text_dim=0, **_):
        from d3rlpy.algos import DiscreteDecisionTransformerConfig

        return DiscreteDecisionTransformerConfig(
            batch_size=batch_size, learning_rate=learning_rate,
            encoder_factory=_encoder(config.size, vocabulary, text_dim),
            context_size=config.context_size, num_layers=config.num_layers, num_heads=config.num_heads,
            max_timestep=config.max_timestep)

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        from d3rlpy.algos import GreedyTransformerActionSampler

        started = time.perf_counter()
        moves, memories = [], []
        for request in requests:
            previous = request.previous.memory if request.previous is not None else None
            wrapper = previous or self.algo.as_stateful_wrapper(self.config.target_return,
                                                                GreedyTransformerActionSampler())
            reward = 0.0 if previous is None else self.config.step_reward
            moves.append(int(wrapper.predict(self.observe(request), reward)))
            memories.append(wrapper)
        plans = self._move_plans(requests, moves, (time.perf_counter() - started) / max(1, len(requests)))
        for plan, memory in zip(plans, memories):
            plan.memory = memory
        return plans


def networks(algo: Any) -> dict[str, torch.nn.Module]:
    modules = algo.impl.modules
    return {k: v for k, v in vars(modules).items() if isinstance(v, torch.nn.Module)}


def save_algorithm(algo: Any, vocabulary: list[str], path: str | Path, meta: dict | None = None) -> Path:
    """``planner_config.json`` + fp16 ``model.safetensors``, written to a side folder and renamed."""
    from d3rlpy.base import LearnableConfigWithShape

    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    shaped = LearnableConfigWithShape(observation_shape=algo.impl.observation_shape,
                                      action_size=algo.impl.action_size, config=algo.config)
    (tmp / "planner_config.json").write_text(json.dumps(
        {"d3rlpy": json.loads(shaped.serialize()), "vocabulary": vocabulary, **(meta or {})}, indent=1))
    tensors = {f"{name}.{k}": v.detach().to(torch.float16).contiguous()
               for name, module in networks(algo).items() for k, v in module.state_dict().items()
               if v.is_floating_point()}
    save_file(tensors, str(tmp / "model.safetensors"))
    if path.exists():
        import shutil

        shutil.rmtree(path)
    tmp.replace(path)
    return path


def load_algorithm(path: Path, device: str = "cpu") -> tuple[Any, list[str]]:
    from d3rlpy.base import LearnableConfigWithShape

    meta = json.loads((path / "planner_config.json").read_text())
    algo = LearnableConfigWithShape.deserialize(json.dumps(meta["d3rlpy"])).create(device=device)
    tensors = load_file(str(path / "model.safetensors"))
    for name, module in networks(algo).items():
        state = module.state_dict()
        for k, v in state.items():
            key = f"{name}.{k}"
            if v.is_floating_point():
                if key not in tensors:
                    raise ValueError(f"{path / 'model.safetensors'}: no tensor {key!r}")
                state[k] = tensors[key].to(v.dtype)
        module.load_state_dict(state)
    return algo, meta["vocabulary"]
