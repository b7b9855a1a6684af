"""Which instance of the goal type the step means: a small ranker learnt from ALFRED's train split.

On a fully observed kitchen PIP's goal channel picks the wrong apple in about four of ten episodes with
several apples, and counting the types the words name beside each instance
(``adapters/film/instance_grounding.py``) is a coin toss away from where it was chosen. ALFRED's steps
describe the walk from where the agent stands ("turn left and go to the counter by the sink"), so the
ranker reads each instance where the agent sees it: ahead or aside, how far to walk, how many named types
stand within 1 m of it, beside the step's and the next step's sentence embeddings (the frozen text encoder
PIP reads, MiniLM). Relations the words state are features too (``relation_features``): a named type
touching the instance (the receptacle it stands in), how far the nearest named one is, on which side of
it the instance stands for someone facing it ("the counter left of the sink"), and the instance's side and
walk among the others ("the far right cabinet"). A two-layer MLP scores each instance; a softmax over the
instances on the map gives the probability that it is the one. A ranker reads the first
``feature_dim`` features, so one trained before the relations (``builtin:alfred-train``) still loads.

The FILM slot asks it where a plan ends with several instances of the goal type on the map
(``ArrivalConfig.instance_ranker``): when the ranker's top probability reaches ``ranker_confidence``, its
instance becomes the one psi walks to and PIP's own choices become the hedged others; below that, PIP's
goal channel chooses as before. ``adapters/alfred/ranker_training.py`` trains it; ``builtin:alfred-train``
(15 features) and ``builtin:alfred-relations`` (all of them) are shipped.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import torch
from diffusers.configuration_utils import ConfigMixin, register_to_config
from diffusers.models.modeling_utils import ModelMixin
from scipy import ndimage
from torch import nn

from adapters.film.arrival import CELL_M, EIGHT_CONNECTED, Instance, fine_centre
from adapters.film.conventions import humanize
from adapters.film.geometry import FILM_CELLS
from adapters.film.instance_grounding import is_named, text_words
from adapters.film.room_prior import NOT_OBJECTS
from film_pip.grid import bfs_distances
from film_pip.types import PlanRequest
from mapping.canvas import pool_max

RANKERS_DIR = Path(__file__).resolve().parent / "rankers"
UNREACHABLE_M = 15.0
FEATURES = ("ahead_m", "left_m", "distance_m", "ahead_cos", "left_sin", "walk_m", "cells", "types_near",
            "named_near_step", "named_near_next", "walk_over_nearest_m", "is_nearest", "named_step_below_best",
            "named_next_below_best", "log_instances",
            # relations: appended so that a ranker trained on the first 15 (feature_dim) reads its own
            "touching_step", "touching_next", "named_m_step", "named_m_next", "side_of_named_step",
            "side_of_named_next", "side_among_step", "side_among_next", "far_among_step", "behind_step",
            "turn_side_step")
SIDE_OF = re.compile(r"\b(left|right)(?:[- ]hand)? (?:side )?of\b|\bthe (?:far |lower |upper |bottom |top |middle )*"
                     r"(left|right)\b")
FAR, NEAR = re.compile(r"\b(far|across|other side|opposite)\b"), re.compile(r"\b(closest|nearest|near|closer)\b")
BEHIND, TURN = re.compile(r"\b(around|behind)\b"), re.compile(r"\b(left|right)\b")
NAMED_FAR_M = 6.0


def goal_instances(goal_fine: np.ndarray) -> tuple[np.ndarray, int]:
    """The instances of FILM's 5 cm goal map (``planner_inputs["goal"]``) on the 25 cm canvas: its
    connected parts (8-neighbour) pooled x5, labelled 1..n, and n. The FILM slot's last leg
    (``weighted_instances``) sees the same parts."""
    return ndimage.label(pool_max(np.asarray(goal_fine) > 0.5, FILM_CELLS), structure=EIGHT_CONNECTED)


def candidate_features(request: PlanRequest, goal_type: str, parts: np.ndarray, n: int, step_text: str,
                       next_text: str, radius_cells: int = 4) -> np.ndarray:
    """(n, len(FEATURES)) float32: each instance as the agent sees it (``FEATURES``). Ahead and left are
    in the agent's frame (FILM's heading: 0 faces +column, 90 faces +row)."""
    names, labels = request.label_names, request.labels
    goal = humanize(goal_type)
    grid = request.passable.copy()
    grid[request.agent] = True
    walk = bfs_distances(grid, request.agent).astype(np.float64)
    walk[walk < 0] = np.inf
    size = 2 * radius_cells + 1
    others = [k for k in np.unique(labels) if names[k] != goal and names[k] not in NOT_OBJECTS]
    near = {k: ndimage.binary_dilation(labels == k, np.ones((size, size), bool)) for k in others}
    word_sets = [text_words(t) - set(goal.split()) for t in (step_text, next_text)]
    heading = np.radians(request.heading or 0)
    masks = [parts == k + 1 for k in range(n)]
    rows = []
    for mask in masks:
        rr, cc = np.nonzero(mask)
        dr, dc = rr.mean() - request.agent[0], cc.mean() - request.agent[1]
        ahead = (dc * np.cos(heading) + dr * np.sin(heading)) * CELL_M
        left = (dr * np.cos(heading) - dc * np.sin(heading)) * CELL_M
        distance = float(np.hypot(ahead, left))
        ring = ndimage.binary_dilation(mask, EIGHT_CONNECTED) & ~mask
        walk_m = float(walk[ring].min()) * CELL_M if ring.any() else np.inf
        types_near = [k for k in others if near[k][mask].any()]
        named = [sum(is_named(names[k], words) for k in types_near) for words in word_sets]
        rows.append([ahead, left, distance, ahead / (distance + 1e-3), left / (distance + 1e-3),
                     min(walk_m, UNREACHABLE_M), len(rr), len(types_near)] + named)
    f = np.asarray(rows, np.float64)
    relative = np.stack([f[:, 5] - f[:, 5].min(), (np.argsort(np.argsort(f[:, 5], kind="stable")) == 0),
                         f[:, 8] - f[:, 8].max(), f[:, 9] - f[:, 9].max(), np.full(n, np.log(n))], 1)
    named = [np.isin(labels, [k for k in others if is_named(names[k], words)]) for words in word_sets]
    relations = relation_features(request.passable, masks, named, (step_text, next_text), f[:, 1], f[:, 5], f[:, 3],
                                  f[:, 4])
    return np.concatenate([f, relative, relations], 1).astype(np.float32)


def side_sign(text: str) -> float:
    """+1 where ``text`` places something on the left ("left of the sink", "the far left cabinet"), -1 on
    the right, 0 for neither or both."""
    sides = [a or b for a, b in SIDE_OF.findall(text.lower())]
    return float(np.sign(sides.count("left") - sides.count("right")))


def relation_features(passable: np.ndarray, masks: list[np.ndarray], named: list[np.ndarray],
                      texts: tuple[str, str], left_m: np.ndarray, walk_m: np.ndarray, ahead_cos: np.ndarray,
                      left_sin: np.ndarray) -> np.ndarray:
    """(n, 11) for the instances' ``masks``, given the cells of the types each of ``texts`` names
    (``named``): for each sentence, whether a named type touches the instance and how far the nearest one
    is; on which side of that one the instance stands for a viewer facing it from the floor (signed by
    the side the sentence names); the instance's side and walk among the instances (signed by the
    sentence's side and far/near words); and, from the step's opening, behind and the side it turns to."""
    n = len(masks)
    floor_to = ndimage.distance_transform_edt(~passable, return_distances=False, return_indices=True)
    centres = [np.round(np.argwhere(m).mean(0)).astype(int) for m in masks]
    touching, named_m, side_of, side_among = [], [], [], []
    for text, cells in zip(texts, named):
        sign = side_sign(text)
        if not cells.any():
            touching.append(np.zeros(n))
            named_m.append(np.full(n, NAMED_FAR_M))
            side_of.append(np.zeros(n))
        else:
            dist, near = ndimage.distance_transform_edt(~cells, return_indices=True)
            touching.append(np.array([ndimage.binary_dilation(m, EIGHT_CONNECTED)[cells].any() for m in masks], float))
            named_m.append(np.array([min(dist[m].min() * CELL_M, NAMED_FAR_M) for m in masks]))
            rows = []
            for c in centres:
                x = near[:, c[0], c[1]]  # the named cell nearest the instance, and the floor cell facing it
                d = x - floor_to[:, x[0], x[1]]
                o = c - x
                rows.append(sign * np.clip((o[0] * d[1] - o[1] * d[0]) / (np.hypot(*d) + 1e-6) * CELL_M, -3, 3))
            side_of.append(np.array(rows))
        side_among.append(sign * (left_m - left_m.mean()))
    step = texts[0].lower()
    far = float(bool(FAR.search(step))) - float(bool(NEAR.search(step)))
    opening = step[:40]
    turn = TURN.search(opening)
    turn_sign = 0.0 if turn is None else (1.0 if turn.group(1) == "left" else -1.0)
    behind = float(bool(BEHIND.search(opening)))
    return np.stack(touching + named_m + side_of + side_among
                    + [far * (walk_m - walk_m.mean()), behind * -ahead_cos, turn_sign * left_sin], 1)


class InstanceRankerModel(ModelMixin, ConfigMixin):
    """Scores (B, N) for (B, N, F) instance features, their (B, N) mask and (B, T) sentence embeddings."""

    @register_to_config
    def __init__(self, feature_dim: int = len(FEATURES), text_dim: int = 768, text_proj: int = 32,
                 hidden: int = 64, dropout: float = 0.1, feature_mean: list | None = None,
                 feature_std: list | None = None, text_encoder: str = "minilm", radius_cells: int = 4):
        super().__init__()
        self.text = nn.Linear(text_dim, text_proj)
        self.score = nn.Sequential(nn.Linear(feature_dim + text_proj, hidden), nn.ReLU(), nn.Dropout(dropout),
                                   nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        mean = torch.tensor(feature_mean or [0.0] * feature_dim, dtype=torch.float32)
        std = torch.tensor(feature_std or [1.0] * feature_dim, dtype=torch.float32)
        self.register_buffer("mean", mean, persistent=False)
        self.register_buffer("std", std, persistent=False)

    def forward(self, features: torch.Tensor, mask: torch.Tensor, text: torch.Tensor) -> torch.Tensor:
        x = (features - self.mean.to(features.dtype)) / self.std.to(features.dtype)
        t = self.text(text)[:, None, :].expand(-1, x.shape[1], -1)
        scores = self.score(torch.cat([x, t], -1)).squeeze(-1)
        return scores.masked_fill(~mask, float("-inf"))


class InstanceRanker:
    """The model with its text encoder: ``probabilities`` of each goal instance on a request's map."""

    def __init__(self, model: InstanceRankerModel, text_encoder=None):
        from film_pip.text_encoders.base import build_text_encoder

        self.model = model.float().eval()
        self.encoder = text_encoder or build_text_encoder({"type": model.config.text_encoder})
        self._embedded: dict[str, np.ndarray] = {}

    @classmethod
    def load(cls, spec: str) -> "InstanceRanker":
        """``builtin:NAME`` (shipped in ``adapters/film/rankers``) or a folder ``save_pretrained`` wrote."""
        path = RANKERS_DIR / spec.split(":", 1)[1] if spec.startswith("builtin:") else Path(spec)
        if not (path / "config.json").is_file():
            raise ValueError(f"{path}: not an instance ranker (no config.json)")
        return cls(InstanceRankerModel.from_pretrained(path, torch_dtype=torch.float32))

    def embed(self, texts: list[str]) -> np.ndarray:
        """(len(texts), D) sentence embeddings, cached per string."""
        new = [t for t in dict.fromkeys(texts) if t not in self._embedded]
        if new:
            with torch.no_grad():
                rows = self.encoder.embed_labels(new).float().numpy()
            self._embedded.update(zip(new, rows))
        return np.stack([self._embedded[t] for t in texts])

    def text_vector(self, step_text: str, next_text: str) -> np.ndarray:
        return self.embed([step_text, next_text]).reshape(-1)

    def probabilities(self, request: PlanRequest, goal_type: str, parts: np.ndarray, n: int, step_text: str,
                      next_text: str = "") -> np.ndarray:
        """(n,) the ranker's probability for each of the goal's instances (``goal_instances``: ``parts``
        labelled 1..n), seen from the request's agent cell and heading."""
        f = candidate_features(request, goal_type, parts, n, step_text, next_text, self.model.config.radius_cells)
        f = f[:, : self.model.config.feature_dim]
        with torch.no_grad():
            scores = self.model(torch.from_numpy(f)[None], torch.ones(1, n, dtype=torch.bool),
                                torch.from_numpy(self.text_vector(step_text, next_text))[None])
        return torch.softmax(scores[0], 0).numpy()


def put_first(instances: list[Instance], chosen: np.ndarray, goal_fine: np.ndarray, pool: int) -> list[Instance]:
    """``chosen`` (a canvas mask of one instance) as the instance the last leg must reach (weight 1), and
    the others, PIP's first choice among them, as hedges (weight at most 0.99)."""
    others = [Instance(i.mask, i.centre, min(i.weight, 0.99)) for i in instances if not (i.mask & chosen).any()]
    return [Instance(chosen, fine_centre(goal_fine, chosen, pool), 1.0)] + others


@lru_cache(maxsize=4)
def load_ranker(spec: str) -> InstanceRanker:
    return InstanceRanker.load(spec)
