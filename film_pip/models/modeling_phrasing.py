"""``model.phrasing_reader_layers``: a reader that rewrites any phrasing into the phrasing the planner knows.

A planner trained on a world's templates reads those templates exactly, and any shift of its token
inputs unteaches it (benchmarks/NOTES.md, "Language that generalises"). This reader leaves that
planner as it is. It reads the encoder's contextual token states of one sentence of whatever the user
wrote and writes, word piece by word piece, the world's canonical phrasing of that sentence's
constraint ("Stack X cube on top of Y cube."). The pipeline reads an instruction a sentence at a time
(one constraint is one sentence) and joins what was written; the encoder then reads the result, and
the UNet's cross-attention reads those contextual states exactly as it reads the templates. It is
trained on sentences from the world's instruction grammar, each paired with its canonical phrasing,
by cross-entropy on the canonical phrasing's word pieces (``train.phrasing_reader_steps``).

It writes a sentence, never a parsed constraint, and nothing in the code reads a relation word: what
"under", "supports" or the order of the colours mean is learned from the grammar. Two earlier readers
are in NOTES: one wrote the canonical phrasing's token states directly, by mean squared error, and the
SI planner was sensitive to what was left of the error; one read whole instructions, and a sentence
alone was written right where the same sentence beside another was not.

The output has ``tokens_per_sentence`` word pieces, the canonical sentence's length without its special
tokens; each is a learned query that attends to the sentence's token states and to the other queries.
"""

from __future__ import annotations

import torch
from diffusers import ModelMixin
from diffusers.configuration_utils import ConfigMixin, register_to_config


class PhrasingReader(ModelMixin, ConfigMixin):
    @register_to_config
    def __init__(self, token_dim: int, width: int = 256, layers: int = 2, heads: int = 4,
                 max_positions: int = 32, tokens_per_sentence: int = 0, vocabulary: list[int] | None = None):
        super().__init__()
        self.norm_in = torch.nn.LayerNorm(token_dim)
        self.inp = torch.nn.Linear(token_dim, width)
        self.position = torch.nn.Embedding(max_positions, width)
        enc = torch.nn.TransformerEncoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True, norm_first=True)
        self.encoder = torch.nn.TransformerEncoder(enc, layers, enable_nested_tensor=False)
        dec = torch.nn.TransformerDecoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True, norm_first=True)
        self.decoder = torch.nn.TransformerDecoder(dec, layers)
        self.out = self._head(len(vocabulary or []))

    def _head(self, words: int) -> torch.nn.Module | None:
        if not words:  # not trained yet: set_geometry makes it
            return None
        return torch.nn.Sequential(torch.nn.LayerNorm(self.config.width), torch.nn.Linear(self.config.width, words))

    @property
    def output_length(self) -> int:
        """Word pieces written for one sentence."""
        if not self.config.tokens_per_sentence or not self.config.vocabulary:
            raise ValueError("this phrasing reader has not been trained (it has no canonical phrasing to write)")
        return self.config.tokens_per_sentence

    def set_geometry(self, tokens_per_sentence: int, vocabulary: list[int]) -> None:
        """Fixed from the canonical phrasings before training, and saved in the config: their word pieces
        per sentence and the encoder's token ids they use (the words the reader can write)."""
        if tokens_per_sentence > self.config.max_positions:
            raise ValueError(f"phrasing reader: {tokens_per_sentence} tokens a sentence do not fit its "
                             f"{self.config.max_positions} positions")
        vocabulary = [int(v) for v in vocabulary]
        if vocabulary != list(self.config.vocabulary or []):
            self.out = self._head(len(vocabulary)).to(self.device, self.dtype)
        self.register_to_config(tokens_per_sentence=tokens_per_sentence, vocabulary=vocabulary)

    def forward(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, L, D) encoder states of one sentence each and their (B, L) mask -> (B, T, V) logits over the
        vocabulary for each of the canonical sentence's T word pieces."""
        h = self.encoder(self.inp(self.norm_in(tokens)), src_key_padding_mask=~mask)
        q = self.position.weight[: self.output_length].expand(len(tokens), -1, -1)
        return self.out(self.decoder(q, h, memory_key_padding_mask=~mask))

    @torch.no_grad()
    def write(self, tokens: torch.Tensor, mask: torch.Tensor) -> list[list[int]]:
        """The encoder's token ids of the canonical sentence written for each sentence."""
        choice = self(tokens, mask).argmax(-1)
        return torch.tensor(self.config.vocabulary, device=choice.device)[choice].tolist()
