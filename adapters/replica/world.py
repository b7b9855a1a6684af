"""The egocentric replica world (docs/architecture.md, docs/formats.md): recorded or live frames -> perception -> mapping
-> the FILM planner slot.

- ``film-pip run configs/replay-pip.yaml``: every recording under ``world.recordings`` through the
  pipeline, open loop (``run``); per episode the map IoU, target recall, agreement with the
  expert's actions, ms per stage, and a GIF of frame | map | plan.
- ``film-pip eval configs/replica-pip.yaml --episodes E --output R``: the agent live in the replica
  (``evaluate``, see ``adapters.replica.closed_loop``).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field, field_validator

from adapters.alfred.episodes import episode_line, read_episodes
from adapters.alfred.play import first_episodes
from adapters.film.arrival import ArrivalConfig
from adapters.film.fmm_backend import FILMFMM
from adapters.film.planner import FILMPlanner
from adapters.film.search import SearchConfig
from adapters.replica.closed_loop import evaluate_closed_loop
from adapters.replica.commands import record_command
from adapters.replica.detector_training import train_detector
from adapters.replica.pipeline import build_module
from adapters.replica.recording import Recording, RecordingError, find_recordings
from adapters.replica.replay import replay
from film_pip import registry
from film_pip.config import StrictModel, TypedConfig, typed_config
from film_pip.episode_files import EpisodeError, evaluate_episodes
from film_pip.planners.fmm import FMMPlanner
from film_pip.shipped import shipped_path
from film_pip.world import World


class MappingConfig(StrictModel):
    band: tuple[float, float] = Field((0.15, 1.8), description="obstacle height band above the floor, metres")
    voxel: float = Field(0.025, gt=0, description="voxel edge, metres")
    max_range: float = Field(5.0, gt=0, description="depth beyond this is not mapped, metres")


class DetectorDataConfig(StrictModel):
    """Where the ``learned`` detector's training frames come from (``film-pip train``, target: world)."""

    recordings: str = Field("runs/replica-seg/recordings", description="recorded once, reused when present")
    split: Literal["train", "valid_seen", "valid_unseen"] = "train"
    episodes: int = Field(400, ge=1)
    max_actions: int | None = Field(30, ge=1, description="only experts of at most this many moves")
    seed: int = 0


class ReplicaWorldConfig(TypedConfig):
    type: Literal["replica"] = "replica"
    recordings: str = Field("tests/data/recordings", description="a recording folder, or a folder of them; "
                            "relative paths are tried from the working directory, then from the checkout")
    detector: Any = Field(default_factory=lambda: {"type": "replay"}, description="a film_pip.detectors entry")
    depth: Any = Field(default_factory=lambda: {"type": "sensor"}, description="a film_pip.depth entry")
    mapping: MappingConfig = Field(default_factory=MappingConfig)
    gif: bool = Field(True, description="write a GIF of frame | map | plan per episode")
    target_min_pixels: int = Field(20, ge=1, description="pixels of the target in a frame that count as 'in view'")
    alfred_root: str | None = Field(None, description="closed loop and recording: ALFRED data; null = "
                                         "$FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder")
    detector_data: DetectorDataConfig = Field(default_factory=DetectorDataConfig)
    search: SearchConfig = Field(default_factory=SearchConfig,
                                 description="the FILM slot's search for a goal object not yet seen")
    arrival: ArrivalConfig = Field(default_factory=ArrivalConfig,
                                   description="the FILM slot's walk to the goal object once it is seen")

    @field_validator("detector", mode="before")
    @classmethod
    def _detector(cls, value: Any) -> BaseModel:
        return typed_config("world.detector", registry.detectors, value)

    @field_validator("depth", mode="before")
    @classmethod
    def _depth(cls, value: Any) -> BaseModel:
        return typed_config("world.depth", registry.depth_sources, value)


class ReplicaWorld(World):
    config_class = ReplicaWorldConfig
    name = "replica"
    capabilities = frozenset({"run", "train"})

    @classmethod
    def commands(cls) -> list:
        return [(None, record_command)]

    def reference_planner(self):
        return FILMFMM()

    def episode_line(self, episode) -> str:
        return episode_line(episode)

    def example_episodes(self, n: int) -> list:
        """ALFRED navigation episodes, which the closed loop plays live (``evaluate``)."""
        return first_episodes(n, self.config.alfred_root)

    def modules(self) -> tuple[Any, Any]:
        c = self.config
        return (build_module("world.detector", registry.detectors, c.detector),
                build_module("world.depth", registry.depth_sources, c.depth))

    def recordings(self) -> Iterable[Recording | RecordingError]:
        for folder in find_recordings(shipped_path(self.config.recordings)):
            try:
                yield Recording(folder)
            except RecordingError as err:
                yield err

    def run(self, planner, output: str | Path, progress: bool = True, log=None, limit: int | None = None,
            echo=None) -> dict:
        """Replay every recording; one result line each in ``OUTPUT/results.jsonl`` (resumable),
        GIFs beside it, and ``results.summary.json``."""
        out = Path(output)
        detector, depth = self.modules()
        slot = (planner if isinstance(planner, FILMPlanner)
                else FILMPlanner(planner, self.config.search, self.config.arrival))
        mapping = self.config.mapping.model_dump()
        items = list(self.recordings())[:limit]
        reference = (None if isinstance(slot.backend, FMMPlanner)
                     else FILMPlanner(FMMPlanner(), self.config.search, self.config.arrival))

        def play_one(rec: Recording) -> tuple[dict, dict]:
            gif = out / f"{rec.folder.name}.gif" if self.config.gif else None
            try:
                result = replay(rec, detector, depth, slot, gif, self.config.target_min_pixels, reference, **mapping)
            except (RecordingError, ValueError) as err:
                raise EpisodeError(str(err)) from None
            except (KeyError, TypeError, IndexError) as err:  # a field the checks above let through
                raise EpisodeError(f"{rec.folder / 'episode.json'}: field {err} is missing or malformed") from None
            if echo is not None:
                echo(episode_report(result))
            return result, {"id": rec.id, **result["ms_per_step"]}

        return evaluate_episodes(items, out / "results.jsonl", play_one, summarize_replay, progress=progress, log=log)

    def train(self, cfg, resume: bool = False, log=print, progress: bool = True) -> Path:
        """``train.target: world``: train the learned detector (see ``detector_training``)."""
        return train_detector(cfg, resume, log, progress)

    def read(self, path: str | Path):
        return read_episodes(path)

    def evaluate(self, planner, items, otf=None, *, output: str | Path, progress: bool = True, log=None, **_) -> dict:
        return evaluate_closed_loop(self, planner, items, output=output, progress=progress, log=log)


def episode_report(r: dict) -> str:
    """One line per replayed episode: map quality, agreement, time per stage."""
    f = lambda v: "n/a" if v is None else f"{v:.3f}"  # noqa: E731
    ms = ", ".join(f"{k} {v:.1f}" for k, v in r["ms_per_step"].items())
    target = ("recalled" if r["target_recalled"] else "MISSED") if r["target_in_view"] else "never in view"
    fmm = f" (Fast Marching on the same maps: {r['action_agreement_fmm']:.2f})" if "action_agreement_fmm" in r else ""
    return (f"{r['id']}: {r['frames']} frames | obstacle IoU {f(r.get('obstacle_iou'))} (canvas "
            f"{f(r.get('obstacle_iou_canvas'))}) | semantic mIoU {f(r.get('semantic_miou'))} | target {target} | "
            f"actions agreeing with the expert's {r['action_agreement']:.2f}{fmm} | ms/step {ms}")


def summarize_replay(results: Path, metrics: Path) -> dict:
    rows = [json.loads(line) for line in results.read_text().splitlines() if line.strip()]
    if not rows:
        return {"episodes": 0}

    def mean(key: str) -> float | None:
        vals = [r[key] for r in rows if r.get(key) is not None]
        return round(sum(vals) / len(vals), 4) if vals else None

    seen = [r for r in rows if r["target_in_view"]]
    stages = sorted({k for r in rows for k in r["ms_per_step"]})
    frames = sum(r["frames"] for r in rows)
    return {
        "episodes": len(rows), "frames": frames,
        "obstacle_iou": mean("obstacle_iou"), "obstacle_iou_canvas": mean("obstacle_iou_canvas"),
        "semantic_miou": mean("semantic_miou"),
        "target_in_view": len(seen),
        "target_recall": round(sum(r["target_recalled"] for r in seen) / len(seen), 4) if seen else None,
        "action_agreement": round(sum(r["action_agreement"] * r["frames"] for r in rows) / frames, 4),
        **({"action_agreement_fmm": round(sum(r["action_agreement_fmm"] * r["frames"] for r in rows) / frames, 4)}
           if all("action_agreement_fmm" in r for r in rows) else {}),
        "ms_per_step": {k: round(sum(r["ms_per_step"].get(k, 0) * r["frames"] for r in rows) / frames, 2)
                        for k in stages},
    }
