"""``planner.type=pick_place_dd``: the decision diffuser on a pick-and-place world (the Kuka world's
Table 3 DD row), a diffusers ``UNet1DModel`` over the next ``horizon`` states, as DD on the grid
(film_pip/planners/diffusion_1d.py) denoises the agent's next cells.

- A state is, per movable object (the world's ``pick_place_objects()``), the mean row and column of the
  cells it shows on the canvas (scaled to [-1, 1]) and whether it shows at all (1 / -1): a cube set on
  another hides it. The first state is inpainted as the current one at every denoising step.
- The condition: the canvas's ids and the one-hot constraint tokens (film_pip/planners/pick_place.py's
  observation) through ``PickPlaceConditioner``.
- ``InverseDynamics`` reads the move between two consecutive states: one of the pick-and-place ids, or
  "stop" (the state stays).
The move read between the current state and the next is painted for the world's psi as the other
pick-and-place baselines paint theirs. Training: ``film-pip train`` (film_pip/diffusion_1d_training.py),
from the world's ``pick_place_rollouts``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import torch
import torch.nn.functional as F
from diffusers import DDIMScheduler, UNet1DModel
from pydantic import Field

from film_pip.config import TypedConfig
from film_pip.models.modeling_diffusion_1d import InverseDynamics, build_unet_1d, denoise_input, make_scheduler_1d
from film_pip.models.modeling_pick_place import PickPlaceConditioner
from film_pip.planners.base import Planner, required_checkpoint
from film_pip.planners.pick_place import (action_id, action_move, paint_move, pick_place_extras, pick_place_observation,
                                         table_paint)
from film_pip.types import Plan, PlanRequest

SIZES = {"paper": {"embed_dim": 4, "conv_channels": [16, 16], "condition_channels": 16, "block_out_channels": [16, 32],
                   "object_pool": False},
         "strong": {"embed_dim": 16, "conv_channels": [32, 32, 32], "condition_channels": 64,
                    "block_out_channels": [64, 128], "object_pool": True}}


def object_state(request: PlanRequest, objects: list[str]) -> np.ndarray:
    """(3 * len(objects),): each object's mean (row, col) on the canvas in [-1, 1] and whether it shows."""
    h, w = request.shape
    ids = {name: i for i, name in enumerate(request.label_names)}
    out = []
    for name in objects:
        rows, cols = np.nonzero(request.labels == ids.get(name, -1))
        if len(rows):
            out += [rows.mean() / max(1, h - 1) * 2 - 1, cols.mean() / max(1, w - 1) * 2 - 1, 1.0]
        else:
            out += [0.0, 0.0, -1.0]
    return np.asarray(out, dtype=np.float32)


def state_after(request: PlanRequest, objects: list[str], pick: str, place: str | None,
                clearance: int) -> np.ndarray:
    """The state one move leads to, as the canvas would show it: the picked object where the place is (the
    place hidden under it), or on the free spot the table paint ranks first."""
    state = object_state(request, objects).reshape(len(objects), 3)
    p = objects.index(pick)
    if place is not None:
        q = objects.index(place)
        state[p] = state[q] if state[q, 2] > 0 else state[p]
        state[q] = (0.0, 0.0, -1.0)
    else:
        ids = {name: i for i, name in enumerate(request.label_names)}
        paint = table_paint(request.labels, [ids[o] for o in objects if o in ids], ids.get(pick, -1), clearance)
        r, c = np.unravel_index(int(np.argmax(paint)), paint.shape)
        h, w = request.shape
        state[p] = (r / max(1, h - 1) * 2 - 1, c / max(1, w - 1) * 2 - 1, 1.0)
    return state.ravel()


class PickPlaceDDPlanner(Planner):
    kind: ClassVar[str] = "dd"
    trainer: ClassVar[str] = "diffusion_1d"
    capability: ClassVar[str] = "pick_place_rollouts"

    class Config(TypedConfig):
        type: Literal["pick_place_dd"] = "pick_place_dd"
        checkpoint: str | None = Field(None, description="a checkpoint folder, or builtin:NAME for a shipped one")
        size: Literal["paper", "strong"] = "strong"
        horizon: int = Field(8, ge=2, description="states per plan, the current one first; a multiple of 2")
        num_inference_steps: int = Field(5, ge=1)
        table_clearance: int = Field(3, ge=0, description="cells kept free around other objects when a move "
                                     "sets its object down on the table")
        seed: int = 0
        device: str = "cpu"

    config_class = Config

    def __init__(self, config: Config, networks: dict | None = None, vocabulary: list[str] | None = None,
                 objects: list[str] | None = None, **_: object):
        super().__init__(config)
        if networks is None:
            path = required_checkpoint(config, "pick-and-place DD")
            networks, vocabulary, objects = load_pick_place_networks(path, config.device)
        self.networks, self.vocabulary, self.objects = networks, list(vocabulary or []), list(objects or [])
        self.scheduler: DDIMScheduler = networks.get("scheduler") or make_scheduler_1d()
        self.generator = torch.Generator().manual_seed(config.seed)

    # -- training hooks (film_pip/diffusion_1d_training.py) ------------------------------------------
    @classmethod
    def world_extras(cls, world: Any) -> dict:
        return pick_place_extras(world)

    @classmethod
    def build_networks(cls, config: Config, vocabulary_size: int, height: int, width: int,
                       objects: list[str] = (), vocabulary: list[str] = ()) -> dict:
        size = SIZES[config.size]
        n = len(objects)
        ids = [list(vocabulary).index(o) + 1 for o in objects]
        return {"conditioner": PickPlaceConditioner(vocabulary_size, height, width, ids, size["embed_dim"],
                                                    size["condition_channels"], size["object_pool"],
                                                    tuple(size["conv_channels"])),
                "unet": build_unet_1d(3 * n, size["condition_channels"], config.horizon, size["block_out_channels"]),
                "inverse_dynamics": InverseDynamics(state_dim=3 * n, actions=n * (n + 1) + 1, hidden=128)}

    @classmethod
    def examples(cls, world: Any, cfg: Any, log) -> dict[str, np.ndarray]:
        """Per state of each rollout: the observation, the next ``horizon`` states (the current first; after
        the last move the state it leads to, repeated) and the moves between them (then "stop")."""
        objects, vocabulary, h = list(world.pick_place_objects()), world.vocabulary(), cfg.planner.horizon
        stop = len(objects) * (len(objects) + 1)
        obs, states, moves = [], [], []
        for rollout in world.pick_place_rollouts(cfg.data, log=log):
            if not rollout:
                continue
            seq = [object_state(r, objects) for r, _, _ in rollout]
            last, pick, place = rollout[-1]
            seq.append(state_after(last, objects, pick, place, cfg.planner.table_clearance))
            acts = [action_id(objects, p, q) for _, p, q in rollout]
            for k, (request, _, _) in enumerate(rollout):
                obs.append(pick_place_observation(request, vocabulary))
                ahead = seq[k:k + h]
                states.append(np.stack(ahead + [seq[-1]] * (h - len(ahead))))
                todo = acts[k:k + h - 1]
                moves.append(todo + [stop] * (h - 1 - len(todo)))
        if not obs:
            raise ValueError("the world gave no pick-and-place rollout to learn from")
        return {"obs": np.stack(obs), "states": np.stack(states).astype(np.float32),
                "moves": np.asarray(moves, dtype=np.int64)}

    @classmethod
    def loss(cls, nets: dict, batch: dict[str, torch.Tensor], scheduler, generator) -> torch.Tensor:
        x0 = batch["states"].transpose(1, 2)  # (B, 3 * objects, horizon)
        noise = torch.randn(x0.shape, generator=generator)
        t = torch.randint(0, scheduler.config.num_train_timesteps, (x0.shape[0],), generator=generator)
        noisy = scheduler.add_noise(x0, noise, t)
        noisy[:, :, 0] = x0[:, :, 0]  # the current state is given, as at planning time
        pred = nets["unet"](denoise_input(noisy, nets["conditioner"](batch["obs"])), t).sample
        a, b = x0[:, :, :-1].transpose(1, 2), x0[:, :, 1:].transpose(1, 2)
        logits = nets["inverse_dynamics"](a, b)
        return F.mse_loss(pred[:, :, 1:], x0[:, :, 1:]) + F.cross_entropy(
            logits.reshape(-1, logits.shape[-1]), batch["moves"].reshape(-1))

    # -- planning ----------------------------------------------------------------------------------
    def reset(self, episode_info=None) -> None:
        self.generator.manual_seed(self.config.seed)

    def plan(self, request: PlanRequest) -> Plan:
        return self.plan_batch([request])[0]

    @torch.no_grad()
    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        started = time.perf_counter()
        nets = self.networks
        obs = torch.from_numpy(np.stack([pick_place_observation(r, self.vocabulary) for r in requests]))
        now = torch.from_numpy(np.stack([object_state(r, self.objects) for r in requests]))
        cond = nets["conditioner"](obs)
        x = torch.randn((len(requests), now.shape[1], self.config.horizon), generator=self.generator)
        self.scheduler.set_timesteps(self.config.num_inference_steps)
        for t in self.scheduler.timesteps:
            x[:, :, 0] = now
            pred = nets["unet"](denoise_input(x, cond), t).sample
            x = self.scheduler.step(pred, t, x, generator=self.generator).prev_sample
        x[:, :, 0] = now
        logits = nets["inverse_dynamics"](x[:, :, 0], x[:, :, 1])
        logits[:, -1] = -torch.inf  # a plan is asked for while a move is still due: never "stop"
        seconds = (time.perf_counter() - started) / len(requests)
        plans = []
        for request, a in zip(requests, logits.argmax(-1).tolist()):
            pick, place = action_move(self.objects, a)
            plan = paint_move(request, self.objects, pick, place, self.config.table_clearance)
            plan.denoiser_calls, plan.seconds = self.config.num_inference_steps, seconds
            plans.append(plan)
        return plans


def load_pick_place_networks(path: Path, device: str = "cpu") -> tuple[dict, list[str], list[str]]:
    info = json.loads((path / "planner_config.json").read_text())
    kinds = {"conditioner": PickPlaceConditioner, "unet": UNet1DModel, "inverse_dynamics": InverseDynamics}
    nets = {name: kind.from_pretrained(path / name, torch_dtype=torch.float32).to(device).eval()
            for name, kind in kinds.items()}
    nets["scheduler"] = DDIMScheduler.from_pretrained(path / "scheduler")
    return nets, info["vocabulary"], info["objects"]

