"""The networks that read a pick-and-place observation (film_pip/planners/pick_place.py: the canvas's label
ids, then the one-hot constraint tokens, each broadcast over the canvas).

``PickPlaceTrunk``: label and word ids embedded through one table, the words' sum beside every cell, 3 x 3
convolutions, then either each object's mean feature over its cells with whether it shows (``object_pool``)
or the flattened grid (the paper's networks). The d3rlpy encoder of the CQL / BC baselines and the decision
diffuser's ``PickPlaceConditioner`` both put their heads on it.
"""

from __future__ import annotations

import torch
from diffusers import ConfigMixin, ModelMixin
from diffusers.configuration_utils import register_to_config
from torch import nn


class PickPlaceTrunk(nn.Module):
    def __init__(self, height: int, width: int, vocabulary_size: int, object_ids: list[int], embed_dim: int,
                 conv_channels: list[int], object_pool: bool):
        super().__init__()
        self.object_ids, self.object_pool = list(object_ids), object_pool
        self.embed = nn.Embedding(vocabulary_size + 1, embed_dim)
        convs: list[nn.Module] = []
        width_in = 2 * embed_dim
        for c in conv_channels:
            convs += [nn.Conv2d(width_in, c, 3, padding=1), nn.ReLU()]
            width_in = c
        self.convs = nn.Sequential(*convs)
        self.features = len(self.object_ids) * (width_in + 1) + embed_dim if object_pool else width_in * height * width

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        ids = x.long()
        words = self.embed(ids[:, 1:, 0, 0]) * (ids[:, 1:, 0, 0] > 0).unsqueeze(-1)  # (B, T, E), 0 for none
        bag = words.sum(1)
        cells = self.embed(ids[:, 0])  # (B, H, W, E)
        out = self.convs(torch.cat([cells, bag[:, None, None, :].expand_as(cells)], -1).permute(0, 3, 1, 2))
        if not self.object_pool:
            return out.flatten(1)
        pooled = []
        for oid in self.object_ids:
            mask = (ids[:, 0] == oid).unsqueeze(1).float()
            n = mask.sum((2, 3))
            pooled += [(out * mask).sum((2, 3)) / n.clamp(min=1), (n > 0).float()]
        return torch.cat([*pooled, bag], 1)


class PickPlaceConditioner(ModelMixin, ConfigMixin):
    """The decision diffuser's condition: the trunk's features projected to ``condition_channels``."""

    @register_to_config
    def __init__(self, vocabulary_size: int, height: int, width: int, object_ids: list[int], embed_dim: int = 4,
                 condition_channels: int = 16, object_pool: bool = False, conv_channels: tuple[int, ...] = (16, 16)):
        super().__init__()
        self.trunk = PickPlaceTrunk(height, width, vocabulary_size, object_ids, embed_dim, list(conv_channels),
                                    object_pool)
        self.proj = nn.Sequential(nn.Linear(self.trunk.features, condition_channels), nn.Mish())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.proj(self.trunk(obs))
