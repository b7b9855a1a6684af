"""A world plugin: a small grid with walls and a few named items; the instruction names the item to
walk to. It reads and writes its own JSON Lines episodes, evaluates any registered planner, and
generates episodes; ``check_world`` passes on it.

Episode line: ``{"format": 1, "id": "c0", "size": [6, 6], "walls": [[1, 2]], "start": [0, 0],
"items": {"key": [5, 5]}, "instruction": "walk to the key", "target": "key"}``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from film_pip.config import TypedConfig
from film_pip.episode_files import evaluate_episodes, read_lines
from film_pip.grid import bfs_distances, in_grid, step_cell
from film_pip.types import PlanRequest
from film_pip.world import World

ITEMS = ("key", "door", "lamp", "chest")
PHRASES = ("walk to the {}", "go to the {}", "find the {}", "the {}, please")
LABELS = ["floor", "wall", *ITEMS]


class CorridorEpisode(BaseModel):
    model_config = ConfigDict(extra="forbid")
    format: Literal[1] = 1
    id: str
    size: tuple[int, int]
    walls: list[tuple[int, int]] = []
    start: tuple[int, int]
    items: dict[str, tuple[int, int]]
    instruction: str
    target: str

    @model_validator(mode="after")
    def _consistent(self) -> "CorridorEpisode":
        h, w = self.size
        if h < 2 or w < 2 or h * w > 4096:
            raise ValueError(f"size {list(self.size)}: between 2 x 2 and 4096 cells")
        for name, cell in [("start", self.start), *((f"items.{k}", v) for k, v in self.items.items())]:
            if not in_grid(tuple(cell), (h, w)):
                raise ValueError(f"{name} {list(cell)} is outside the {h} x {w} grid")
            if tuple(cell) in {tuple(c) for c in self.walls}:
                raise ValueError(f"{name} {list(cell)} is a wall")
        if unknown := set(self.items) - set(ITEMS):
            raise ValueError(f"items: unknown {sorted(unknown)}; one of {', '.join(ITEMS)}")
        if self.target not in self.items:
            raise ValueError(f"target {self.target!r} is not among the items {sorted(self.items)}")
        return self


class CorridorConfig(TypedConfig):
    type: Literal["corridor"] = "corridor"
    size: tuple[int, int] = (8, 8)
    wall_density: float = Field(0.2, ge=0, lt=0.6)
    max_steps: int = Field(64, ge=1)


class CorridorWorld(World):
    name = "corridor"
    config_class = CorridorConfig
    capabilities = frozenset({"generate"})

    def reference_planner(self):
        from film_pip_example.planner import NearestNamedPlanner

        return NearestNamedPlanner()

    def episode_line(self, episode: CorridorEpisode) -> str:
        return json.dumps(episode.model_dump(mode="json"))

    def read(self, path: str | Path):
        return read_lines(CorridorEpisode, path)

    def generate(self, n: int, seed: int) -> list[CorridorEpisode]:
        rng = np.random.default_rng(seed)
        h, w = self.config.size
        episodes = []
        while len(episodes) < n:
            walls = rng.random((h, w)) < self.config.wall_density
            free = [tuple(int(v) for v in c) for c in np.argwhere(~walls)]
            if len(free) < 1 + len(ITEMS):
                continue
            picks = rng.choice(len(free), 1 + len(ITEMS), replace=False)
            start, cells = free[picks[0]], [free[i] for i in picks[1:]]
            target = ITEMS[int(rng.integers(len(ITEMS)))]
            items = dict(zip(ITEMS, cells))
            if bfs_distances(~walls, start)[items[target]] < 0:
                continue  # the target must be reachable
            phrase = PHRASES[int(rng.integers(len(PHRASES)))]
            episodes.append(CorridorEpisode(
                id=f"c{seed}-{len(episodes)}", size=(h, w), start=start, items=items, target=target,
                walls=[tuple(int(v) for v in c) for c in np.argwhere(walls)], instruction=phrase.format(target)))
        return episodes

    def request(self, ep: CorridorEpisode, agent: tuple[int, int]) -> PlanRequest:
        labels = np.zeros(ep.size, dtype=np.int64)
        for cell in ep.walls:
            labels[tuple(cell)] = LABELS.index("wall")
        for name, cell in ep.items.items():
            labels[tuple(cell)] = LABELS.index(name)
        return PlanRequest(labels=labels, label_names=list(LABELS), passable=labels != LABELS.index("wall"),
                           agent=agent, instruction=ep.instruction)

    def play(self, planner, ep: CorridorEpisode) -> tuple[dict, dict]:
        started = time.perf_counter()
        planner.reset({"id": ep.id})
        request = self.request(ep, tuple(ep.start))
        plan = planner.plan(request)
        agent, steps, refused = tuple(ep.start), 0, 0
        for action in plan.actions[: self.config.max_steps]:
            nxt = step_cell(agent, action)
            steps += 1
            if not in_grid(nxt, ep.size) or not request.passable[nxt]:
                refused += 1  # a move into a wall or off the grid is refused and counted
                continue
            agent = nxt
        success = agent == tuple(ep.items[ep.target])
        return ({"id": ep.id, "success": success, "steps": steps, "refused_moves": refused},
                {"id": ep.id, "seconds": time.perf_counter() - started})

    def evaluate(self, planner, items: Iterable, otf=None, *, output: str | Path, progress: bool = True,
                 log=None, **_) -> dict:
        return evaluate_episodes(items, output, lambda ep: self.play(planner, ep), summarize,
                                 progress=progress, log=log)


def summarize(results: Path, metrics: Path) -> dict:
    rows = [json.loads(line) for line in Path(results).read_text().splitlines() if line.strip()]
    if not rows:
        return {"episodes": 0}
    return {"episodes": len(rows), "success_rate": 100.0 * sum(r["success"] for r in rows) / len(rows),
            "refused_moves": sum(r["refused_moves"] for r in rows)}
