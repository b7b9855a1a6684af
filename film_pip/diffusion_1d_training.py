"""``film-pip train`` for DP and DD (film_pip/planners/diffusion_1d.py), on the same expert rollouts that the
offline-RL baselines export (a world's ``expert_rollouts``).

Each state of a rollout gives one example: the grid observation, the next ``horizon`` moves (padded with
STOP after the target) and the agent's next ``horizon`` cells (padded with the target's cell). The run folder
is a PIP run's: ``config.yaml``, ``log.jsonl`` (losses, then the learning curve of the EMA weights),
``checkpoint-N`` (the newest two), ``final`` (fp16). Batches and noise come from a generator seeded by the
step, so a resumed run repeats the uninterrupted one.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np
import torch
import torch.nn.functional as F
from diffusers.optimization import get_cosine_schedule_with_warmup
from diffusers.training_utils import EMAModel
from safetensors.numpy import load_file, save_file
from tqdm.auto import tqdm

from film_pip import registry
from film_pip.config import ExperimentConfig, dump_config
from film_pip.grid import step_cell
from film_pip.models.modeling_diffusion_1d import MOVES, STOP, cells_to_unit, denoise_input, make_scheduler_1d
from film_pip.planners.diffusion_1d import save_networks
from film_pip.planners.grid_encoder import grid_observation
from film_pip.run_folder import Checkpointer, cached, open_run_folder, resume_point


def sequence_examples(rollouts: Iterable[list], vocabulary: list[str], horizon: int) -> dict[str, np.ndarray]:
    obs, moves, cells = [], [], []
    for rollout in rollouts:
        if not rollout:
            continue
        path = [r.agent for r, _ in rollout] + [step_cell(rollout[-1][0].agent, rollout[-1][1])]
        route = [m for _, m in rollout]
        for k, (request, _) in enumerate(rollout):
            obs.append(grid_observation(request, vocabulary))
            ahead = route[k:k + horizon]
            moves.append(ahead + [STOP] * (horizon - len(ahead)))
            seen = path[k:k + horizon]
            cells.append(seen + [path[-1]] * (horizon - len(seen)))
    if not obs:
        raise ValueError("the world gave no expert rollout to learn from")
    return {"obs": np.stack(obs), "moves": np.asarray(moves, dtype=np.int64), "cells": np.asarray(cells, np.int16)}


def diffusion_1d_loss(kind: str, nets: dict, batch: dict[str, torch.Tensor], scheduler, generator) -> torch.Tensor:
    obs, moves, cells = batch["obs"], batch["moves"], batch["cells"]
    h, w = obs.shape[-2:]
    if kind == "dp":
        x0 = F.one_hot(moves, MOVES).float().transpose(1, 2) * 2 - 1
    else:
        x0 = cells_to_unit(cells, h, w).transpose(1, 2)
    noise = torch.randn(x0.shape, generator=generator)
    t = torch.randint(0, scheduler.config.num_train_timesteps, (x0.shape[0],), generator=generator)
    noisy = scheduler.add_noise(x0, noise, t)
    if kind == "dd":
        noisy[:, :, 0] = x0[:, :, 0]  # the current cell is given, as at planning time
    pred = nets["unet"](denoise_input(noisy, nets["grid_vector"](obs)), t).sample
    loss = F.mse_loss(pred, x0) if kind == "dp" else F.mse_loss(pred[:, :, 1:], x0[:, :, 1:])
    if kind == "dd":  # the inverse dynamics: the move between each two consecutive cells, on the true cells
        a, b = x0[:, :, :-1].transpose(1, 2), x0[:, :, 1:].transpose(1, 2)
        logits = nets["inverse_dynamics"](a, b)
        loss = loss + F.cross_entropy(logits.reshape(-1, MOVES), moves[:, :-1].reshape(-1))
    return loss


def _examples(cfg: ExperimentConfig, world: Any, planner_cls: type, out: Path, log: Callable) -> dict[str, np.ndarray]:
    fields = {"world": cfg.world.model_dump(mode="json"), "data": cfg.data.model_dump(mode="json"),
              "horizon": cfg.planner.horizon}
    own = getattr(planner_cls, "examples", None)  # a planner with its own examples (pick-and-place DD)
    if own is not None:
        fields["planner"] = cfg.planner.type
    key = json.dumps(fields, sort_keys=True)
    started = time.perf_counter()
    build = (lambda: own(world, cfg, log)) if own is not None else (
        lambda: sequence_examples(world.expert_rollouts(cfg.data, log=log), world.vocabulary(), cfg.planner.horizon))
    data, built = cached(out / "examples.safetensors", key, build, _save_examples, lambda path: load_file(str(path)))
    if built:
        log(f"built {len(data['obs'])} examples in {time.perf_counter() - started:.1f}s ({out / 'examples.safetensors'})")
    return data


def _save_examples(data: dict[str, np.ndarray], path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    save_file(data, str(tmp))
    tmp.replace(path)


def train_diffusion_1d(cfg: ExperimentConfig, planner_cls: type, resume: bool = False, overwrite: bool = False,
                       log: Callable[[str], None] = print, progress: bool = True) -> Path:
    tc = cfg.train
    out = open_run_folder(Path(tc.output_dir), dump_config(cfg), resume, overwrite, log)
    if tc.num_threads:
        torch.set_num_threads(tc.num_threads)
    torch.manual_seed(tc.seed)
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    world.require(getattr(planner_cls, "capability", "expert_rollouts"), f"train (planner.type={cfg.planner.type})")
    vocabulary = world.vocabulary()
    extras = planner_cls.world_extras(world)
    data = {k: torch.from_numpy(v) for k, v in _examples(cfg, world, planner_cls, out, log).items()}
    h, w = data["obs"].shape[-2:]
    nets = planner_cls.build_networks(cfg.planner, len(vocabulary), h, w, vocabulary=vocabulary, **extras)
    loss_of = getattr(planner_cls, "loss", None) or (
        lambda nets_, batch, sched, gen: diffusion_1d_loss(planner_cls.kind, nets_, batch, sched, gen))
    params = [p for m in nets.values() for p in m.parameters()]
    optimizer = torch.optim.AdamW(params, lr=tc.learning_rate, weight_decay=tc.weight_decay)
    lr_scheduler = get_cosine_schedule_with_warmup(optimizer, tc.warmup_steps, tc.max_steps)
    ema = EMAModel(params, decay=tc.ema_decay)
    scheduler = make_scheduler_1d()
    ckpt, modules = Checkpointer(out), list(nets.values())
    start, wall_before = 0, 0.0
    if resume:
        start, wall_before = resume_point(ckpt, lambda p: ckpt.load(p, modules, optimizer, lr_scheduler, ema), log,
                                          out / "log.jsonl")
    log(f"{cfg.planner.type} ({cfg.planner.size}): {sum(p.numel() for p in params)} parameters, "
        f"{len(data['obs'])} examples, batch {tc.batch_size}, {tc.max_steps} steps")
    started, running = time.perf_counter(), []
    bar = tqdm(range(start, tc.max_steps), desc="train", disable=not progress, dynamic_ncols=True,
               initial=start, total=tc.max_steps)
    for step in bar:
        generator = torch.Generator().manual_seed(tc.seed * 1_000_003 + step)
        idx = torch.randint(0, len(data["obs"]), (tc.batch_size,), generator=generator)
        loss = loss_of(nets, {k: v[idx] for k, v in data.items()}, scheduler, generator)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        lr_scheduler.step()
        ema.step(params)
        running.append(loss.item())
        done = step + 1
        wall = wall_before + time.perf_counter() - started
        rows = []
        if done % 25 == 0:
            rows.append({"step": done, "loss": round(float(np.mean(running)), 6), "wall_seconds": round(wall, 1)})
            running = []
        if tc.eval_every and done % tc.eval_every == 0:
            curve = _eval_ema(planner_cls, cfg, nets, params, ema, vocabulary, world, extras)
            rows.append({"eval": {"step": done, "wall_seconds": round(wall, 1), **curve}})
            log(f"step {done}: {curve}")
        if rows:  # the log is opened only for the steps that write to it
            with open(out / "log.jsonl", "a") as f:
                f.write("".join(json.dumps(r) + "\n" for r in rows))
        if done % tc.checkpoint_every == 0 or done == tc.max_steps:
            ckpt.save(done, modules, optimizer, lr_scheduler, ema, {"wall_seconds": round(wall, 1)})
    wall = wall_before + time.perf_counter() - started
    ema.copy_to(params)
    final = save_networks(nets, vocabulary, out / "final",
                          {"kind": planner_cls.kind, "horizon": cfg.planner.horizon,
                           "training": {"steps": tc.max_steps, "wall_seconds": round(wall, 1),
                                        "examples": len(data["obs"])}, **extras})
    log(f"trained {tc.max_steps} steps in {wall / 60:.1f} min -> {final}")
    return final


def _eval_ema(planner_cls: type, cfg: ExperimentConfig, nets: dict, params, ema: EMAModel, vocabulary, world,
              extras: dict) -> dict:
    ema.store(params)
    ema.copy_to(params)
    try:
        for m in nets.values():
            m.eval()
        planner = planner_cls(cfg.planner, networks=nets, vocabulary=vocabulary, **extras)
        return world.quick_eval(planner, cfg.train.eval_episodes, seed=10_000 + cfg.data.seed, otf=cfg.onthefly)
    finally:
        ema.restore(params)
        for m in nets.values():
            m.train()
