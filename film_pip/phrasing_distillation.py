"""``train.phrasing_reader_steps``: the phrasing reader learns to write the canonical phrasing.

Each sentence of a training instruction that the world paired with its canonical phrasing (the same
constraints in the phrasing the UNet was trained on, one sentence per constraint) is one example, with
the canonical sentence in its place: the reader reads the encoder's states of the sentence alone and is
fitted, by cross-entropy, to the canonical sentence's word pieces. The UNet takes
no part, so a step costs a few milliseconds of transformer work and any planner that reads the
canonical phrasing can be given the reader afterwards (``train.init_from``).

A held-out share of the distinct sentences (picked by a hash of the text, so the same ones at every
run) measures, every tenth of the steps, the share of word pieces written right and the share of
sentences whose whole canonical sentence was written right ("written right").
"""

from __future__ import annotations

import hashlib
import math
import time
from typing import Callable

import torch
from tqdm.auto import tqdm

from film_pip.data import PlanDataset
from film_pip.models.pipeline_pip import PIPPipeline, split_sentences


def _held_out(text: str, share: float) -> bool:
    return int(hashlib.sha1(text.encode()).hexdigest()[:8], 16) < share * 0xFFFFFFFF


def _geometry(pipe: PIPPipeline, canonical: list[str]) -> tuple[int, list[int], dict[str, list[int]]]:
    """(word pieces per sentence, the ids they use, the ids of each) of the canonical sentences, which
    must all have the same number of word pieces."""
    distinct = list(dict.fromkeys(canonical))
    pieces = dict(zip(distinct, pipe.text_encoder.word_pieces(distinct)))
    per = len(next(iter(pieces.values())))
    for text, ids in pieces.items():
        if len(ids) != per:
            raise ValueError(f"phrasing reader: the canonical sentence {text!r} has {len(ids)} word pieces, not "
                             f"{per}; the canonical sentences must all have the same length")
    return per, sorted({i for ids in pieces.values() for i in ids}), pieces


def sentence_pairs(instructions: list[str], canonical: list[str | None],
                   log: Callable[[str], None] = print) -> list[tuple[str, str]]:
    """The distinct (sentence, canonical sentence) pairs of the instructions the world gave a canonical
    phrasing, matched in order; an instruction with another number of sentences is left out."""
    pairs, skipped = {}, 0
    for text, canon in zip(instructions, canonical):
        if not canon:
            continue
        said, meant = split_sentences(text), split_sentences(canon)
        if len(said) != len(meant):
            skipped += 1
            continue
        pairs.update(dict.fromkeys(zip(said, meant)))
    if skipped:
        log(f"phrasing reader: {skipped} instructions have another number of sentences than their canonical "
            "phrasing; left out")
    return list(pairs)


def _targets(pieces: list[list[int]], index: dict[int, int]) -> torch.Tensor:
    """(B, T) class index of each canonical word piece."""
    return torch.tensor([[index[i] for i in ids] for ids in pieces], dtype=torch.long)


def _evaluate(pipe: PIPPipeline, pairs: list[tuple[str, str]], pieces: dict[str, list[int]],
              index: dict[int, int]) -> dict:
    """Word pieces and whole sentences written right over held-out (sentence, canonical) pairs."""
    reader = pipe.phrasing_reader
    reader.eval()
    right_pieces = right = 0
    with torch.no_grad():
        for start in range(0, len(pairs), 256):
            chunk = pairs[start: start + 256]
            logits = reader(*pipe.embed_instructions([t for t, _ in chunk]))
            hit = logits.argmax(-1).cpu() == _targets([pieces[c] for _, c in chunk], index)
            right_pieces += int(hit.sum())
            right += int(hit.all(1).sum())
    reader.train()
    total = max(len(pairs), 1)
    return {"word_pieces_right_pct": round(100 * right_pieces / (total * reader.output_length), 3),
            "written_right_pct": round(100 * right / total, 2), "held_out_sentences": len(pairs)}


def distill_phrasing_reader(pipe: PIPPipeline, dataset: PlanDataset, steps: int, batch_size: int, lr: float,
                            seed: int, log: Callable[[str], None] = print, progress: bool = True,
                            held_out_share: float = 0.03) -> dict:
    """Fit ``pipe.phrasing_reader`` to the dataset's canonical phrasings; returns the held-out figures."""
    started = time.perf_counter()
    reader = pipe.phrasing_reader
    if reader is None:
        raise ValueError("train.phrasing_reader_steps needs a phrasing reader: set model.phrasing_reader_layers")
    pairs = sentence_pairs(dataset.instructions, dataset.instruction_canonical or [], log)
    if not pairs:
        raise ValueError("train.phrasing_reader_steps: this world gives no canonical phrasing of its "
                         "training instructions")
    per, vocabulary, pieces = _geometry(pipe, [c for _, c in pairs])
    reader.set_geometry(per, vocabulary)
    index = {i: k for k, i in enumerate(vocabulary)}
    train = [p for p in pairs if not _held_out(p[0], held_out_share)]
    held = [p for p in pairs if _held_out(p[0], held_out_share)]
    opt = torch.optim.AdamW(reader.parameters(), lr=lr, weight_decay=0.01)
    warmup = min(100, max(1, steps // 20))
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(1.0, s / max(1, steps)))))
    gen = torch.Generator().manual_seed(seed)
    reader.train()
    every = max(1, steps // 10)
    curve = []
    bar = tqdm(range(steps), desc="phrasing reader", disable=not progress, dynamic_ncols=True)
    for step in bar:
        batch = [train[i] for i in torch.randint(0, len(train), (batch_size,), generator=gen).tolist()]
        tokens, mask = pipe.embed_instructions([t for t, _ in batch])
        logits = reader(tokens.to(reader.device), mask.to(reader.device))
        target = _targets([pieces[c] for _, c in batch], index).to(logits.device)
        loss = torch.nn.functional.cross_entropy(logits.flatten(0, 1), target.flatten())
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(reader.parameters(), 1.0)
        opt.step()
        sched.step()
        bar.set_postfix(loss=f"{loss.item():.4f}")
        if held and ((step + 1) % every == 0 or step + 1 == steps):
            figures = {"step": step + 1, "loss": round(loss.item(), 5), **_evaluate(pipe, held, pieces, index)}
            curve.append(figures)
            log("phrasing reader: " + ", ".join(f"{k} {v}" for k, v in figures.items()))
    reader.eval()
    pipe.forget_rewrites()
    return {"phrasing_reader_steps": steps, "tokens_per_sentence": per, "vocabulary": len(vocabulary),
            "training_sentences": len(train), "wall_seconds": round(time.perf_counter() - started, 1),
            "curve": curve}
