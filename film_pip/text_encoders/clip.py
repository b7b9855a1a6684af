"""CLIP's text tower (the paper's encoder), loaded from a local directory or the HF cache."""

from __future__ import annotations

from typing import Literal

import torch
from transformers import CLIPTextModel, CLIPTokenizer

from film_pip.config import TypedConfig
from film_pip.text_encoders.base import TextEncoder


class CLIPConfig(TypedConfig):
    type: Literal["clip"] = "clip"
    path: str = "openai/clip-vit-base-patch32"
    max_length: int = 77


class CLIPEncoder(TextEncoder):
    config_class = CLIPConfig
    name = "clip"

    def __init__(self, config: CLIPConfig | None = None):
        super().__init__()
        self.config = config or CLIPConfig()
        try:
            self.tokenizer = CLIPTokenizer.from_pretrained(self.config.path)
            self.model = CLIPTextModel.from_pretrained(self.config.path).eval()
        except OSError as err:
            raise OSError(
                f"text_encoder.path={self.config.path!r}: no CLIP text model there; no model hub is "
                "reachable, so point it at a local directory holding config.json, the weights, "
                "vocab.json and merges.txt"
            ) from err

    @property
    def label_dim(self) -> int:
        return self.model.config.hidden_size

    token_dim = label_dim

    @torch.no_grad()
    def _run(self, texts: list[str]):
        batch = self.tokenizer(texts, padding=True, truncation=True,
                               max_length=min(self.config.max_length, self.model.config.max_position_embeddings),
                               return_tensors="pt")
        return self.model(**batch), batch["attention_mask"].bool()

    def _embed_labels(self, names: list[str]) -> torch.Tensor:
        out, _ = self._run(names)
        return out.pooler_output  # the EOS token's state, CLIP's sentence embedding

    def embed_text(self, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        out, mask = self._run(list(texts))
        return out.last_hidden_state, mask
