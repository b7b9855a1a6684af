"""The diffusion planner: paint path and goal onto the canvas, then let psi trace them."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from pydantic import Field

from film_pip.config import TypedConfig
from film_pip.models.pipeline_pip import PIPPipeline
from film_pip.planners.base import BUILTIN_DIR, Planner, checkpoint_folder  # noqa: F401 (BUILTIN_DIR: re-exported)
from film_pip.psi import trace_grid4
from film_pip.types import VISITED, Plan, PlanRequest



class PIPConfig(TypedConfig):
    type: Literal["pip"] = "pip"
    checkpoint: str = Field("builtin:compile-mo1g",
                            description="a checkpoint folder, or builtin:NAME for a shipped one")
    num_inference_steps: int = Field(5, ge=1, description="denoising steps of a plan from noise")
    scheduler: Literal["ddim", "dpm", "unipc"] = "ddim"
    guidance_scale: float = Field(1.0, ge=0, description="classifier-free guidance: above 1 for checkpoints "
                                  "trained with train.instruction_dropout; each step then runs twice the batch")
    warm_start: bool = Field(False, description="start a replan from the previous plan, re-noised")
    warm_strength: float = Field(0.4, gt=0, le=1, description="share of the steps a warm replan runs")
    seed: int = 0
    device: str = "cpu"
    psi_threshold: float = Field(0.5, ge=0, le=1)
    psi_detour_cost: float = Field(4.0, ge=0)
    psi_follow_paint: bool = Field(False, description="walk a joined painted path in order instead of "
                                   "taking the cheapest route over it (keeps detours to a waypoint)")


def resolve_checkpoint(spec: str) -> Path:
    return checkpoint_folder(spec, "PIP")


def _trail(request: PlanRequest) -> np.ndarray | None:
    """The cells the canvas shows as visited, where the world marks the agent's trail."""
    if VISITED not in request.label_names:
        return None
    return request.labels == request.label_names.index(VISITED)


class PIPPlanner(Planner):
    config_class = PIPConfig

    def __init__(self, config: PIPConfig | None = None, pipeline: PIPPipeline | None = None, **_: object):
        super().__init__(config or PIPConfig())
        self.pipeline = pipeline or PIPPipeline.from_pretrained(
            resolve_checkpoint(self.config.checkpoint), device=self.config.device)
        self.generator = torch.Generator().manual_seed(self.config.seed)
        world = self.pipeline.meta.get("world", {})
        self.goal_marks_stand = world.get("goal_at", "stand") == "stand"
        # a checkpoint trained on canvases turned to a heading plans on canvases turned the same way
        self.canvas_frame = world.get("canvas_frame", "map")

    def reset(self, episode_info=None) -> None:
        self.generator.manual_seed(self.config.seed)

    def plan(self, request: PlanRequest) -> Plan:
        return self.plan_batch([request])[0]

    def _paint(self, requests: list[PlanRequest], warm: bool) -> tuple[np.ndarray, int]:
        """Raw plans (B, P, H, W) in the map's frame, whatever frame the model paints in."""
        pipe = self.pipeline
        turns = [r.turns_to(self.canvas_frame) for r in requests]
        ids = torch.stack([
            torch.rot90(pipe.label_ids(r.label_names)[torch.as_tensor(r.labels, dtype=torch.long)], k, (0, 1))
            for r, k in zip(requests, turns)
        ])
        init = None
        if warm:
            init = torch.stack([torch.rot90(torch.as_tensor(r.previous.raw), k, (1, 2))  # type: ignore[union-attr]
                                for r, k in zip(requests, turns)])
        known, known_mask = self._known_goals(requests, turns, ids.shape[-2:])
        plans, calls = pipe(ids, [r.instruction for r in requests], self.config.num_inference_steps,
                            generator=self.generator, init=init,
                            strength=self.config.warm_strength if warm else 1.0,
                            scheduler=self.config.scheduler, guidance_scale=self.config.guidance_scale,
                            known=known, known_mask=known_mask)
        raw = plans.cpu().numpy()
        return np.stack([np.rot90(p, -k, (1, 2)) for p, k in zip(raw, turns)]), calls

    def _known_goals(self, requests: list[PlanRequest], turns: list[int],
                     shape: torch.Size) -> tuple[torch.Tensor | None, torch.Tensor | None]:
        """The goal channels that requests give (``PlanRequest.known_goal``), as the pipeline's ``known``
        and ``known_mask``, in the frame the model paints in; (None, None) when none gives one."""
        if all(r.known_goal is None for r in requests):
            return None, None
        if not self.pipeline.model_cfg.goal_channel:
            raise ValueError("a request gives a goal channel (known_goal), but this checkpoint paints none "
                             "(model.goal_channel: false)")
        b, p = len(requests), self.pipeline.plan_channels
        known = torch.zeros((b, p) + tuple(shape))
        mask = torch.zeros((b, p, 1, 1), dtype=torch.bool)
        for i, (r, k) in enumerate(zip(requests, turns)):
            if r.known_goal is not None:
                known[i, 1] = torch.rot90(torch.as_tensor(np.asarray(r.known_goal, np.float32)), k, (0, 1)) * 2.0 - 1.0
                mask[i, 1] = True
        return known, mask

    def plan_batch(self, requests: list[PlanRequest]) -> list[Plan]:
        if not requests:
            return []
        shapes = {r.shape for r in requests}
        if len(shapes) > 1:
            raise ValueError(f"a batch must share one map size, got {sorted(shapes)}")
        warm = [self.config.warm_start and r.previous is not None and r.previous.raw is not None
                for r in requests]
        out: list[Plan | None] = [None] * len(requests)
        for flag in (False, True):
            group = [i for i, w in enumerate(warm) if w == flag]
            if not group:
                continue
            started = time.perf_counter()
            raw, calls = self._paint([requests[i] for i in group], flag)
            share = (time.perf_counter() - started) / len(group)
            for k, i in enumerate(group):
                out[i] = self._trace(requests[i], raw[k], calls, share)
        return out  # type: ignore[return-value]

    def _trace(self, request: PlanRequest, raw: np.ndarray, calls: int, seconds: float) -> Plan:
        started = time.perf_counter()
        maps = (raw + 1.0) / 2.0
        path_map = maps[0]
        goal_map = maps[1] if maps.shape[0] > 1 else None
        # a goal channel that marks the goal object (possibly on a counter) grounds the instruction;
        # the route then ends where the painted path does
        stand_at = goal_map if self.goal_marks_stand else None
        psi = trace_grid4(path_map, stand_at, request.passable, request.agent,
                          threshold=self.config.psi_threshold, detour_cost=self.config.psi_detour_cost,
                          follow_paint=self.config.psi_follow_paint, visited=_trail(request))
        return Plan(path_map=path_map, goal_map=goal_map, waypoints=psi.waypoints, actions=psi.actions,
                    denoiser_calls=calls, seconds=seconds + time.perf_counter() - started,
                    repairs=psi.repairs, fallback=psi.fallback, raw=raw)
