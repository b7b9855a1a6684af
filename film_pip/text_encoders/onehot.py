"""One-hot labels and bag-of-words instructions over a fixed vocabulary (Table 3's "w/ one-hot")."""

from __future__ import annotations

import re
from typing import Literal

import torch

from film_pip.config import TypedConfig
from film_pip.text_encoders.base import TextEncoder

DEFAULT_VOCAB = [
    "free", "obstacle", "agent", "unknown",
    "apple", "carrot", "banana", "lettuce", "orange", "tomato", "grapes", "broccoli",
    "strawberry", "cucumber",
    "north", "northeast", "east", "southeast", "south", "southwest", "west", "northwest",
]


class OneHotConfig(TypedConfig):
    type: Literal["onehot"] = "onehot"
    vocabulary: list[str] = DEFAULT_VOCAB


class OneHotEncoder(TextEncoder):
    """Slot 0 is out-of-vocabulary: an unseen name still embeds (to that slot), never crashes."""

    config_class = OneHotConfig
    name = "onehot"

    def __init__(self, config: OneHotConfig | None = None):
        super().__init__()
        self.config = config or OneHotConfig()
        self.index = {w: i + 1 for i, w in enumerate(self.config.vocabulary)}

    @property
    def label_dim(self) -> int:
        return len(self.index) + 1

    token_dim = label_dim

    def _one_hot(self, words: list[str]) -> torch.Tensor:
        ids = torch.tensor([self.index.get(w.lower(), 0) for w in words], dtype=torch.long)
        return torch.nn.functional.one_hot(ids, self.label_dim).float()

    def _embed_labels(self, names: list[str]) -> torch.Tensor:
        return self._one_hot(names)

    def embed_text(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        words = [[w for w in re.findall(r"[a-zA-Z]+", t) if w.lower() in self.index] or ["<none>"]
                 for t in texts]
        length = max(len(w) for w in words)
        out = torch.zeros(len(texts), length, self.label_dim)
        mask = torch.zeros(len(texts), length, dtype=torch.bool)
        for i, ws in enumerate(words):
            out[i, : len(ws)] = self._one_hot(ws)
            mask[i, : len(ws)] = True
        return out, mask
