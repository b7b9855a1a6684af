"""``planner.type=dp|dd``: Table 2's diffusion policy and decision diffuser on the flattened grid
(film_pip/models/modeling_diffusion_1d.py). Each plan is the next ``horizon`` moves; the on-the-fly loop
executes ``onthefly.replan_every`` of them, refuses and counts a move into a known obstacle, and asks again.
Training: film_pip/diffusion_1d_training.py (``film-pip train configs/dp-mo1g.yaml``).

A checkpoint folder holds ``planner_config.json`` and diffusers folders (``grid_vector``, ``unet``,
``inverse_dynamics`` for DD, ``scheduler``), fp16.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import torch
from diffusers import DDIMScheduler, UNet1DModel
from pydantic import Field

from film_pip.config import TypedConfig
from film_pip.grid import in_grid, step_cell
from film_pip.models.modeling_diffusion_1d import (STOP, GridVector, InverseDynamics, build_unet_1d, cells_to_unit,
                                                   denoise_input, make_scheduler_1d, plan_channels)
from film_pip.planners.base import Planner, required_checkpoint
from film_pip.planners.grid_encoder import grid_observation
from film_pip.types import Plan, PlanRequest

SIZES = {"paper": {"embed_dim": 4, "condition_channels": 16, "block_out_channels": [16, 32]},
         "strong": {"embed_dim": 8, "condition_channels": 64, "block_out_channels": [64, 128]}}


class Diffusion1DConfig(TypedConfig):
    checkpoint: str | None = Field(None, description="a checkpoint folder, or builtin:NAME for a shipped one")
    size: Literal["paper", "strong"] = "strong"
    horizon: int = Field(16, ge=4, description="moves (DD: cells) per plan; a multiple of 2")
    num_inference_steps: int = Field(5, ge=1)
    seed: int = 0
    device: str = "cpu"


class Diffusion1DPlanner(Planner):
    """DP or DD; the subclasses name which."""

    kind: ClassVar[str]
    trainer: ClassVar[str] = "diffusion_1d"  # film-pip train: film_pip/diffusion_1d_training.py

    def __init__(self, config: Diffusion1DConfig, networks: dict | None = None, vocabulary: list[str] | None = None,
                 **_: object):
        super().__init__(config)
        if networks is None:
            networks, vocabulary = load_networks(required_checkpoint(config, "DP / DD"), config.device)
        self.networks, self.vocabulary = networks, list(vocabulary or [])
        self.scheduler: DDIMScheduler = networks.get("scheduler") or make_scheduler_1d()
        self.generator = torch.Generator().manual_seed(config.seed)

    @classmethod
    def world_extras(cls, world: Any) -> dict:
        """What the planner needs from the world beside its vocabulary (``build_networks``' keywords)."""
        return {}

    @classmethod
    def build_networks(cls, config: Diffusion1DConfig, vocabulary_size: int, height: int, width: int,
                       vocabulary: list[str] = ()) -> dict:
        size = SIZES[config.size]
        nets = {"grid_vector": GridVector(vocabulary_size, height, width, size["embed_dim"], size["condition_channels"]),
                "unet": build_unet_1d(plan_channels(cls.kind), size["condition_channels"], config.horizon,
                                      size["block_out_channels"])}
        if cls.kind == "dd":
            nets["inverse_dynamics"] = InverseDynamics()
        return nets

    def reset(self, episode_info=None) -> None:
        self.generator.manual_seed(self.config.seed)

    def plan(self, request: PlanRequest) -> Plan:
        return self.plan_batch([request])[0]

    @torch.no_grad()
    def sample(self, obs: torch.Tensor, agents: torch.Tensor, shape: tuple[int, int]) -> torch.Tensor:
        """(B, P, horizon) denoised plans; DD's first cell is the agent's at every step."""
        nets = self.networks
        cond = nets["grid_vector"](obs)
        b = obs.shape[0]
        x = torch.randn((b, plan_channels(self.kind), self.config.horizon), generator=self.generator)
        start = cells_to_unit(agents, *shape) if self.kind == "dd" else None
        self.scheduler.set_timesteps(self.config.num_inference_steps)
        for t in self.scheduler.timesteps:
            if start is not None:
                x[:, :, 0] = start
            pred = nets["unet"](denoise_input(x, cond), t).sample
            x = self.scheduler.step(pred, t, x, generator=self.generator).prev_sample
        if start is not None:
            x[:, :, 0] = start
        return x

    def decode(self, x: torch.Tensor) -> np.ndarray:
        """(B, horizon) move ids (STOP ends the plan)."""
        if self.kind == "dp":
            return x.argmax(1).numpy()
        inv = self.networks["inverse_dynamics"]
        a, b = x[:, :, :-1].transpose(1, 2), x[:, :, 1:].transpose(1, 2)
        return inv(a, b).argmax(-1).numpy()

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        started = time.perf_counter()
        obs = torch.from_numpy(np.stack([grid_observation(r, self.vocabulary) for r in requests]))
        agents = torch.tensor([r.agent for r in requests])
        moves = self.decode(self.sample(obs, agents, requests[0].shape))
        seconds = (time.perf_counter() - started) / len(requests)
        plans = []
        for request, row in zip(requests, moves):
            actions = []
            for m in row.tolist():
                if m == STOP:
                    break
                actions.append(int(m))
            cells = [request.agent]
            for m in actions:
                nxt = step_cell(cells[-1], m)
                if not in_grid(nxt, request.shape):
                    break
                cells.append(nxt)
            path = np.zeros(request.shape, dtype=np.float32)
            for c in cells:
                path[c] = 1.0
            plans.append(Plan(path_map=path, goal_map=None, waypoints=cells, actions=actions[:len(cells) - 1],
                              denoiser_calls=self.config.num_inference_steps, seconds=seconds))
        return plans


class DPPlanner(Diffusion1DPlanner):
    kind = "dp"

    class Config(Diffusion1DConfig):
        type: Literal["dp"] = "dp"

    config_class = Config


class DDPlanner(Diffusion1DPlanner):
    kind = "dd"

    class Config(Diffusion1DConfig):
        type: Literal["dd"] = "dd"

    config_class = Config


def save_networks(networks: dict, vocabulary: list[str], path: str | Path, meta: dict) -> Path:
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    for name, module in networks.items():
        if name != "scheduler":
            copy.deepcopy(module).half().save_pretrained(path / name, safe_serialization=True)
    (networks.get("scheduler") or make_scheduler_1d()).save_pretrained(path / "scheduler")
    (path / "planner_config.json").write_text(json.dumps({"vocabulary": vocabulary, **meta}, indent=1))
    return path


def load_networks(path: Path, device: str = "cpu") -> tuple[dict, list[str]]:
    info = json.loads((path / "planner_config.json").read_text())
    kinds = {"grid_vector": GridVector, "unet": UNet1DModel, "inverse_dynamics": InverseDynamics}
    nets = {name: kind.from_pretrained(path / name, torch_dtype=torch.float32).to(device).eval()
            for name, kind in kinds.items() if (path / name).is_dir()}
    nets["scheduler"] = DDIMScheduler.from_pretrained(path / "scheduler")
    return nets, info["vocabulary"]
