"""Encoders in sentence-transformers' mean-pooling style, loaded through transformers from a directory."""

from __future__ import annotations

from pathlib import Path

import torch
from transformers import AutoModel, AutoTokenizer

from film_pip.text_encoders.base import TextEncoder


class MeanPooledEncoder(TextEncoder):
    """Labels: the masked mean of the token states, L2-normalised (the sentence embedding).
    Instructions: every contextual token state, so word order reaches the cross-attention."""

    max_length: int = 48

    def _load(self, path: str | Path) -> None:
        self.tokenizer = AutoTokenizer.from_pretrained(str(path))
        self.model = AutoModel.from_pretrained(str(path)).eval()

    @property
    def label_dim(self) -> int:
        return self.model.config.hidden_size

    @property
    def token_dim(self) -> int:
        return self.model.config.hidden_size

    @torch.no_grad()
    def _encode(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        batch = self.tokenizer(texts, padding=True, truncation=True, max_length=self.max_length,
                               return_tensors="pt")
        hidden = self.model(**batch).last_hidden_state
        return hidden, batch["attention_mask"].bool()

    def token_offsets(self, texts: list[str]) -> list[list[tuple[int, int]]]:
        batch = self.tokenizer(list(texts), truncation=True, max_length=self.max_length,
                               return_offsets_mapping=True)
        return [[tuple(o) for o in offsets] for offsets in batch["offset_mapping"]]

    def _embed_labels(self, names: list[str]) -> torch.Tensor:
        hidden, mask = self._encode(names)
        m = mask.unsqueeze(-1).float()
        pooled = (hidden * m).sum(1) / m.sum(1).clamp(min=1e-9)
        return torch.nn.functional.normalize(pooled, dim=-1)

    def embed_text(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        return self._encode(list(texts))
