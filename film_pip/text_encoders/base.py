"""The text-encoder interface and its label cache."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import torch
from pydantic import BaseModel

from film_pip import registry


class TextEncoder(ABC):
    """``embed_labels(names) -> (N, C)`` and ``embed_text(texts) -> (B, L, D), mask (B, L)``.

    Label embeddings are cached per name, since a canvas repeats a handful of labels endlessly.
    """

    config_class: ClassVar[type[BaseModel]]
    name: ClassVar[str]

    def __init__(self) -> None:
        self._label_cache: dict[str, torch.Tensor] = {}

    @property
    @abstractmethod
    def label_dim(self) -> int:
        """C, the width of a label embedding (one canvas cell)."""

    @property
    @abstractmethod
    def token_dim(self) -> int:
        """D, the width of one instruction token embedding."""

    @abstractmethod
    def _embed_labels(self, names: list[str]) -> torch.Tensor:
        """(N, C) float32 embeddings of names that are not cached yet."""

    @abstractmethod
    def embed_text(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, L, D) float32 token embeddings and a (B, L) bool mask of real tokens."""

    def token_offsets(self, texts: list[str]) -> list[list[tuple[int, int]]]:
        """The character span of each token ``embed_text`` gives, (0, 0) for special tokens."""
        raise NotImplementedError(f"the {self.name} encoder does not give token offsets "
                                  "(train.reader_pretrain_steps needs them)")

    def word_pieces(self, texts: list[str]) -> list[list[int]]:
        """The tokenizer's ids of each text's word pieces, special tokens left out (what a phrasing
        reader writes)."""
        tokenizer = self._tokenizer("word pieces")
        return [list(ids) for ids in tokenizer(list(texts), add_special_tokens=False)["input_ids"]]

    def text_of(self, ids: list[int]) -> str:
        """The text that word piece ids spell (``word_pieces``' inverse, up to case and spacing)."""
        return self._tokenizer("text from word pieces").decode(ids, skip_special_tokens=True).strip()

    def _tokenizer(self, what: str):
        tokenizer = getattr(self, "tokenizer", None)
        if tokenizer is None:
            raise NotImplementedError(f"the {self.name} encoder has no tokenizer to give {what} "
                                      "(model.phrasing_reader_layers needs one)")
        return tokenizer

    def embed_labels(self, names: list[str]) -> torch.Tensor:
        missing = [n for n in dict.fromkeys(names) if n not in self._label_cache]
        if missing:
            for n, e in zip(missing, self._embed_labels(missing)):
                self._label_cache[n] = e.detach().float().cpu()
        if not names:
            return torch.zeros(0, self.label_dim)
        return torch.stack([self._label_cache[n] for n in names])

    def spec(self) -> dict:
        """What a checkpoint records to rebuild this encoder."""
        return self.config.model_dump(mode="json")  # type: ignore[attr-defined]


def build_text_encoder(spec: dict | BaseModel) -> TextEncoder:
    if isinstance(spec, BaseModel):
        spec = spec.model_dump()
    cls = registry.text_encoders.get(spec["type"])
    cfg = cls.config_class.model_validate(spec)
    return cls(cfg)
