"""The grid observation of the offline-RL baselines, and the d3rlpy encoder factory that reads it.

An observation is a (4, H, W) uint8 array (the paper's "objects as distinct integers"):
- channel 0: each cell's label as an id into the planner's vocabulary, plus one (0: a label it does not know);
- channel 1: the instruction's target, the same id in every cell;
- channel 2: its reference object (0: none);
- channel 3: the compass direction from the reference to the target, 1-8 (0: none).
The encoder looks each id up in an embedding table (one table for the labels and the objects named, so
"this cell holds the target" is a comparison of two rows), then runs convolutions and fully connected
layers. d3rlpy's algorithms put their own heads on its features.

With ``planner.instruction: text`` (the text row) the instruction reaches the baseline as language instead:
the observation is a pair, the labels' (1, H, W) uint8 ids and the sentence embedding of the instruction by
the experiment's frozen text encoder (for MiniLM, the masked mean of the same token states PIP's
cross-attention reads, L2-normalised). A linear layer turns the embedding into the rows that stand for the
target, the reference and the direction; nothing tells it which label the words name.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

with contextlib.redirect_stderr(io.StringIO()):  # d3rlpy imports the old gym, whose import prints a notice
    import d3rlpy  # noqa: F401
from d3rlpy.dataset import is_tuple_shape
from d3rlpy.models.encoders import EncoderFactory, register_encoder_factory
from d3rlpy.models.torch import Encoder, EncoderWithAction
from torch import nn

from film_pip.grid import COMPASS
from film_pip.types import PlanRequest

CHANNELS = 4
# the continuous-action algorithms act in the move's (row, col) direction: up, down, left, right
MOVE_DIRECTIONS = np.array([(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)], dtype=np.float32)


def nearest_move(direction: np.ndarray) -> np.ndarray:
    """(N, 2) continuous actions -> (N,) the move whose direction is nearest (largest dot product)."""
    return np.argmax(np.asarray(direction, dtype=np.float32) @ MOVE_DIRECTIONS.T, axis=1)


def grid_observation(request: PlanRequest, vocabulary: list[str]) -> np.ndarray:
    """(4, H, W) uint8: the request's labels and the ids its goal hints name (see the module's text)."""
    index = {name: i + 1 for i, name in enumerate(vocabulary)}
    if len(index) > 254:
        raise ValueError(f"a grid observation holds at most 254 labels; the vocabulary has {len(index)}")
    lookup = np.array([index.get(name, 0) for name in request.label_names], dtype=np.uint8)
    hints = request.goal_hints
    obs = np.zeros((CHANNELS, *request.shape), dtype=np.uint8)
    obs[0] = lookup[request.labels]
    obs[1] = index.get(hints.get("target", ""), 0)
    obs[2] = index.get(hints.get("reference", ""), 0)
    direction = hints.get("direction")
    obs[3] = COMPASS.index(direction) + 1 if direction in COMPASS else 0
    return obs


class GridObservation:
    """A request as a baseline's observation: ``grid_observation``, or with a ``text_encoder`` the pair
    (labels, the instruction's sentence embedding) of the text row."""

    def __init__(self, vocabulary: list[str], text_encoder: Any | None = None):
        self.vocabulary, self.text_encoder = list(vocabulary), text_encoder

    @property
    def text_dim(self) -> int:
        return self.text_encoder.label_dim if self.text_encoder is not None else 0

    def extras(self) -> dict:
        """What a run and its checkpoint record of the text row: the encoder's spec and width ({} for ids)."""
        if self.text_encoder is None:
            return {}
        return {"text_encoder": self.text_encoder.spec(), "text_dim": self.text_dim}

    def __call__(self, request: PlanRequest) -> np.ndarray | list[np.ndarray]:
        grid = grid_observation(request, self.vocabulary)
        if self.text_encoder is None:
            return grid
        # embed_labels is the encoder's pooled, normalised sentence embedding, cached per string
        text = self.text_encoder.embed_labels([request.instruction])[0].numpy().astype(np.float32)
        return [grid[:1], text]

    def batch(self, requests: list[PlanRequest]) -> np.ndarray | list[np.ndarray]:
        """The observations of ``requests`` stacked (per part, for the pair)."""
        obs = [self(r) for r in requests]
        if self.text_encoder is None:
            return np.stack(obs)
        return [np.stack([o[0] for o in obs]), np.stack([o[1] for o in obs])]


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes, sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


class _GridTrunk(nn.Module):
    """Embedded ids -> 3 x 3 convolutions -> features. With ``neighbour_scores`` the convolutions are dilated
    (1, 2, 4, 8, ...: they see the whole grid), end in one score per cell, and the features are an MLP of the
    scores of the agent's four neighbour cells (up, down, left, right; 0 off the grid) and whether each lies
    on the grid; otherwise the
    convolutions' output is flattened into the MLP."""

    def __init__(self, shape: tuple[int, int, int], vocabulary_size: int, embed_dim: int,
                 conv_channels: list[int], extra_inputs: int, fc: list[int], target_match: bool = False,
                 agent_id: int = 0, neighbour_scores: bool = False, text_dim: int = 0):
        super().__init__()
        _, h, w = shape[0] if text_dim else shape  # the text row's shape is the pair's
        if neighbour_scores and not agent_id:
            raise ValueError("neighbour_scores needs the agent's label id (agent_id)")
        self.target_match, self.agent_id, self.neighbour_scores = target_match, agent_id, neighbour_scores
        self.labels = nn.Embedding(vocabulary_size + 1, embed_dim)
        self.directions = nn.Embedding(len(COMPASS) + 1, embed_dim)
        self.text_dim = text_dim
        if text_dim:  # the instruction's rows (target, reference, direction) from its sentence embedding
            self.text_goal = nn.Linear(text_dim, 3 * embed_dim)
        convs: list[nn.Module] = []
        width = 4 * embed_dim + (2 * embed_dim + 2 if target_match else 0)
        for k, c in enumerate(conv_channels):
            d = 2 ** k if neighbour_scores and k < len(conv_channels) - 1 else 1
            convs += [nn.Conv2d(width, c, 3, padding=d, dilation=d), nn.ReLU()]
            width = c
        if neighbour_scores:
            convs.append(nn.Conv2d(width, 1, 1))
        self.convs = nn.Sequential(*convs)
        self.fc = _mlp([(8 if neighbour_scores else width * h * w) + extra_inputs, *fc])

    def grid_features(self, x: torch.Tensor | list[torch.Tensor]) -> torch.Tensor:
        ids = (x[0] if self.text_dim else x).long()
        cells = self.labels(ids[:, 0])
        if self.text_dim:
            h, w = ids.shape[-2:]
            target, reference, direction = (
                g[:, None, None].expand(-1, h, w, -1) for g in self.text_goal(x[1].float()).chunk(3, -1))
        else:
            target = self.labels(ids[:, 1])
            reference = self.labels(ids[:, 2])
            direction = self.directions(ids[:, 3].clamp(max=len(COMPASS)))
        parts = [cells, target, reference, direction]
        if self.target_match and self.text_dim:  # the products, and their sums for the exact matches
            on_target, on_reference = cells * target, cells * reference
            parts += [on_target, on_reference, on_target.sum(-1, keepdim=True), on_reference.sum(-1, keepdim=True)]
        elif self.target_match:  # where the named objects are: products of the rows, and exact matches
            parts += [cells * target, cells * reference, (ids[:, 0] == ids[:, 1]).unsqueeze(-1).float(),
                      ((ids[:, 0] == ids[:, 2]) & (ids[:, 2] > 0)).unsqueeze(-1).float()]
        out = self.convs(torch.cat(parts, -1).permute(0, 3, 1, 2))
        if not self.neighbour_scores:
            return out.flatten(1)
        score = torch.nn.functional.pad(out[:, 0], (1, 1, 1, 1))
        inside = torch.nn.functional.pad(torch.ones_like(out[:, 0]), (1, 1, 1, 1))
        h, w = ids.shape[-2:]
        flat = (ids[:, 0] == self.agent_id).flatten(1).float().argmax(1)  # the agent's cell (0 if none)
        r, c = flat // w + 1, flat % w + 1
        b = torch.arange(ids.shape[0], device=ids.device)
        around = [(r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)]
        return torch.stack([score[b, i, j] for i, j in around] + [inside[b, i, j] for i, j in around], 1)


class GridIdEncoder(Encoder):
    def __init__(self, shape, vocabulary_size: int, embed_dim: int, conv_channels: list[int], fc: list[int],
                 target_match: bool = False, agent_id: int = 0, neighbour_scores: bool = False,
                 text_dim: int = 0):
        super().__init__()
        self.trunk = _GridTrunk(shape, vocabulary_size, embed_dim, conv_channels, 0, fc, target_match, agent_id,
                                neighbour_scores, text_dim)

    def forward(self, x: torch.Tensor | list[torch.Tensor]) -> torch.Tensor:
        return self.trunk.fc(self.trunk.grid_features(x))


class GridIdEncoderWithAction(EncoderWithAction):
    """The critic's encoder of the continuous-action algorithms: the action joins the grid's features."""

    def __init__(self, shape, action_size: int, vocabulary_size: int, embed_dim: int,
                 conv_channels: list[int], fc: list[int], target_match: bool = False, agent_id: int = 0,
                 neighbour_scores: bool = False, text_dim: int = 0):
        super().__init__()
        self.trunk = _GridTrunk(shape, vocabulary_size, embed_dim, conv_channels, action_size, fc, target_match,
                                agent_id, neighbour_scores, text_dim)

    def forward(self, x: torch.Tensor | list[torch.Tensor], action: torch.Tensor) -> torch.Tensor:
        return self.trunk.fc(torch.cat([self.trunk.grid_features(x), action], 1))


@dataclass()
class GridIdEncoderFactory(EncoderFactory):
    """``vocabulary_size`` label ids, each embedded in ``embed_dim``; 3 x 3 convolutions of
    ``conv_channels``; fully connected layers of ``fc`` (the last is the feature size). ``target_match``
    adds, per cell, the product of its row with the target's and the reference's rows and whether it holds
    them, so that the first convolution can see where the named objects are. ``neighbour_scores`` (with the
    agent's id, ``agent_id``) makes the trunk fully convolutional, scoring every cell and reading the agent's
    four neighbours: with the flattened trunk behaviour cloning on MO1G sat at chance (cross-entropy ln 4)
    for 1000 steps and left it only for some seeds; with the neighbour scores both seeds left it within 300
    steps (benchmarks/NOTES.md, issue 33)."""

    vocabulary_size: int = 32
    embed_dim: int = 8
    conv_channels: list[int] = field(default_factory=lambda: [16, 16])
    fc: list[int] = field(default_factory=lambda: [40, 40])
    target_match: bool = False
    agent_id: int = 0
    neighbour_scores: bool = False
    text_dim: int = 0  # the text row: the width of the sentence embedding beside the labels

    def create(self, observation_shape) -> GridIdEncoder:
        return GridIdEncoder(_shape(observation_shape), self.vocabulary_size, self.embed_dim,
                             list(self.conv_channels), list(self.fc), self.target_match, self.agent_id,
                             self.neighbour_scores, self.text_dim)

    def create_with_action(self, observation_shape, action_size: int,
                           discrete_action: bool = False) -> GridIdEncoderWithAction:
        if discrete_action:
            raise ValueError("the grid encoder's critic takes continuous actions only")
        return GridIdEncoderWithAction(_shape(observation_shape), action_size, self.vocabulary_size,
                                       self.embed_dim, list(self.conv_channels), list(self.fc), self.target_match,
                                       self.agent_id, self.neighbour_scores, self.text_dim)

    @staticmethod
    def get_type() -> str:
        return "film_pip_grid"


def _shape(observation_shape) -> tuple:
    """d3rlpy's observation shape as a tuple, or for the text row's pair a tuple of two."""
    if is_tuple_shape(observation_shape):
        return tuple(tuple(s) for s in observation_shape)
    return tuple(observation_shape)


register_encoder_factory(GridIdEncoderFactory)
