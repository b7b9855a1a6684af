"""``model.phrasing_reader_layers``: a reader that turns any phrasing into the phrasing the planner knows.

A planner trained on a world's templates reads those templates exactly, and any shift of its token
inputs unteaches it (benchmarks/NOTES.md, "Language that generalises"). This reader leaves that
planner as it is. It reads the encoder's contextual token states of whatever the user wrote and
writes out the token states the same encoder gives the world's canonical phrasing of the same
constraints, one sentence per constraint ("Stack X cube on top of Y cube."). It is trained on
sentences from the world's instruction grammar, each paired with its canonical phrasing, by mean
squared error against the encoder's states of that phrasing (``train.phrasing_reader_steps``).

It outputs continuous token states, never a parsed constraint: the relation between the words
("under", "supports", which colour comes first) is learned from the grammar, and the UNet's
cross-attention reads the result as it reads the templates.

The output has ``edge_tokens + tokens_per_sentence * k`` positions for an instruction of k
sentences (the canonical phrasing's length: [CLS] and [SEP], and a fixed number of word pieces per
sentence). Each output position is a learned query for its slot in its sentence; the input tokens
carry the index of their sentence, and a sentence's queries attend only to that sentence's tokens
(and the special ones), so what is learned for one sentence holds at every place in the
instruction. The queries attend to each other, which carries the canonical states' context from one
sentence to the next. Without that restriction the rewrite of a one-sentence instruction was right
and that of two or three sentences was not (NOTES).
"""

from __future__ import annotations

import torch
from diffusers import ModelMixin
from diffusers.configuration_utils import ConfigMixin, register_to_config


class PhrasingReader(ModelMixin, ConfigMixin):
    @register_to_config
    def __init__(self, token_dim: int, width: int = 256, layers: int = 2, heads: int = 4,
                 max_sentences: int = 8, max_positions: int = 96, edge_tokens: int = 2,
                 tokens_per_sentence: int = 0):
        super().__init__()
        self.norm_in = torch.nn.LayerNorm(token_dim)
        self.inp = torch.nn.Linear(token_dim, width)
        self.sentence = torch.nn.Embedding(max_sentences + 1, width)  # 0: the special tokens
        self.position = torch.nn.Embedding(max_positions, width)
        self.count = torch.nn.Embedding(max_sentences + 1, width)
        enc = torch.nn.TransformerEncoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True, norm_first=True)
        self.encoder = torch.nn.TransformerEncoder(enc, layers, enable_nested_tensor=False)
        dec = torch.nn.TransformerDecoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True, norm_first=True)
        self.decoder = torch.nn.TransformerDecoder(dec, layers)
        self.out = torch.nn.Sequential(torch.nn.LayerNorm(width), torch.nn.Linear(width, token_dim))

    def output_length(self, sentences: int) -> int:
        """Tokens written for an instruction of ``sentences`` sentences."""
        if not self.config.tokens_per_sentence:
            raise ValueError("this phrasing reader has not been trained (tokens_per_sentence is 0)")
        return self.config.edge_tokens + self.config.tokens_per_sentence * sentences

    def set_geometry(self, edge_tokens: int, tokens_per_sentence: int) -> None:
        """Fixed from the canonical phrasings' lengths before training; saved in the config."""
        if self.config.edge_tokens + tokens_per_sentence * self.config.max_sentences > self.config.max_positions:
            raise ValueError(f"phrasing reader: {tokens_per_sentence} tokens a sentence do not fit "
                             f"{self.config.max_sentences} sentences in {self.config.max_positions} positions")
        self.register_to_config(edge_tokens=edge_tokens, tokens_per_sentence=tokens_per_sentence)

    def _queries(self, sentences: torch.Tensor, length: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, T) slot and (B, T) sentence index (0 for the edge tokens) of each output position."""
        per, lead = self.config.tokens_per_sentence, self.config.edge_tokens // 2
        p = torch.arange(length, device=sentences.device)[None].expand(len(sentences), -1)
        body = per * sentences[:, None]
        inside = (p >= lead) & (p < lead + body)
        slot = torch.where(inside, (p - lead) % per, torch.where(p < lead, per + p, per + p - body))
        sentence = torch.where(inside, 1 + (p - lead).div(per, rounding_mode="floor"), torch.zeros_like(p))
        return slot.clamp(max=self.config.max_positions - 1), sentence

    def forward(self, tokens: torch.Tensor, sentence_ids: torch.Tensor, mask: torch.Tensor,
                sentences: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, L, D) encoder states, (B, L) sentence index of each token (1-based, 0 for special tokens),
        (B, L) mask and (B,) sentence counts -> (B, L_out, D) states of the canonical phrasing and their
        (B, L_out) mask."""
        top = self.config.max_sentences
        if int(sentences.max()) > top:
            raise ValueError(f"phrasing reader: an instruction of {int(sentences.max())} sentences; "
                             f"it reads at most {top}")
        sentence_ids = sentence_ids.clamp(0, top)
        h = self.inp(self.norm_in(tokens)) + self.sentence(sentence_ids)
        h = self.encoder(h, src_key_padding_mask=~mask)
        lengths = torch.tensor([self.output_length(int(k)) for k in sentences], device=tokens.device)
        length = int(lengths.max())
        slot, q_sentence = self._queries(sentences, length)
        q = self.position(slot) + self.sentence(q_sentence) + self.count(sentences)[:, None]
        # a sentence's slots see its own tokens and the special ones; the edge slots see every token
        allowed = ((q_sentence[:, :, None] == 0) | (sentence_ids[:, None, :] == 0)
                   | (q_sentence[:, :, None] == sentence_ids[:, None, :])) & mask[:, None, :]
        blocked = (~allowed).repeat_interleave(self.config.heads, 0)
        out = self.out(self.decoder(q, h, memory_mask=blocked))
        out_mask = torch.arange(length, device=tokens.device)[None] < lengths[:, None]
        return out * out_mask.unsqueeze(-1).to(out.dtype), out_mask
