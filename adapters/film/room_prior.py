"""Room priors for the FILM slot's belief search: where an unseen goal object is likely to be.

A prior is a table ``near[target][other]``: over the train split's scenes, the share of the target
type's instances that have an instance of ``other`` within ``radius_cells`` 25 cm cells
(``adapters/alfred/priors.py`` builds it; ``builtin:alfred-train`` is the shipped one). While the goal
object is unseen, ``RoomPrior.goal_channel`` weighs each type on the map by that share (1 for a type
the instruction names, "the counter" for ``CounterTop``), scores every unobserved cell by the heaviest
type within the radius, and paints a blob at the best cell (ties: the nearest to the agent). PIP then
inpaints the path to it (``PlanRequest.known_goal``); with no weighed type on the map it paints its
own belief.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from adapters.film.conventions import humanize
from film_pip.types import AGENT, FREE, OBSTACLE, UNKNOWN, VISITED, PlanRequest

PRIORS_DIR = Path(__file__).resolve().parent / "priors"
GENERIC_WORDS = {"top"}  # "counter top" is named by "counter"
NOT_OBJECTS = {FREE, OBSTACLE, AGENT, UNKNOWN, VISITED}


@dataclass
class RoomPrior:
    near: dict[str, dict[str, float]]  # ALFRED types: near[target][other] in [0, 1]
    radius_cells: int
    scenes: int = 0
    source: str = ""

    def __post_init__(self):
        self._by_name = {humanize(t): {humanize(o): p for o, p in row.items()} for t, row in self.near.items()}

    @classmethod
    def load(cls, spec: str) -> "RoomPrior":
        """``builtin:NAME`` (shipped in ``adapters/film/priors``) or a path to a prior's JSON file."""
        path = PRIORS_DIR / f"{spec.split(':', 1)[1]}.json" if spec.startswith("builtin:") else Path(spec)
        try:
            data = json.loads(path.read_text())
            return cls(near=data["near"], radius_cells=int(data["radius_cells"]), scenes=int(data.get("scenes", 0)),
                       source=str(data.get("source", "")))
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{path}: not a room prior ({type(err).__name__}: {err})") from None

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps({"radius_cells": self.radius_cells, "scenes": self.scenes,
                                          "source": self.source, "near": self.near}, indent=1, sort_keys=True) + "\n")

    def weights(self, goal_type: str, names: list[str], instruction: str) -> np.ndarray:
        """One weight per canvas label: the prior's share for the goal type, 1 for a type the
        instruction names; 0 for the goal type itself and for labels that are not objects."""
        row = self._by_name.get(humanize(goal_type), {})
        goal, words = humanize(goal_type), set(re.findall(r"[a-z]+", instruction.lower()))
        out = np.zeros(len(names))
        for i, name in enumerate(names):
            if name == goal or name in NOT_OBJECTS:
                continue
            named = bool(words) and set(name.split()) - GENERIC_WORDS <= words
            out[i] = 1.0 if named else row.get(name, 0.0)
        return out

    def goal_channel(self, request: PlanRequest, goal_type: str | None, sigma: float) -> np.ndarray | None:
        """(H, W) in [0, 1]: a blob of width ``sigma`` cells at the likeliest unobserved cell, or None
        when nothing on the map weighs (or the whole map is observed)."""
        if goal_type is None or request.observed is None or request.observed.all():
            return None
        weights = self.weights(goal_type, request.label_names, request.instruction)
        size = 2 * self.radius_cells + 1
        score = np.zeros(request.shape)
        for label in np.unique(request.labels):
            if weights[label] > 0:
                near = ndimage.binary_dilation(request.labels == label, np.ones((size, size), bool))
                score = np.maximum(score, weights[label] * near)
        score[request.observed] = 0.0
        best = score.max()
        if best <= 0:
            return None
        rows, cols = np.nonzero(score >= best - 1e-9)
        k = int(np.argmin(np.hypot(rows - request.agent[0], cols - request.agent[1])))
        rr, cc = np.indices(request.shape)
        return np.exp(-((rr - rows[k]) ** 2 + (cc - cols[k]) ** 2) / (2.0 * max(sigma, 1e-3) ** 2))
