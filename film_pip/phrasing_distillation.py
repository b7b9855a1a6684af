"""``train.phrasing_reader_steps``: the phrasing reader learns to write the canonical phrasing's states.

Each training instruction that the world paired with its canonical phrasing (the same constraints in
the phrasing the UNet was trained on) is one example: the reader reads the encoder's states of the
instruction and is fitted, by mean squared error, to the encoder's states of the canonical phrasing.
The UNet takes no part, so a step costs a few milliseconds of transformer work and any planner that
reads the canonical phrasing can be given the reader afterwards (``train.init_from``).

A held-out share of the instructions (picked by a hash of the text, so the same ones at every run)
measures, every tenth of the steps, the error relative to the targets' variance and how often the
rewrite is nearer its own canonical phrasing than any other of the same length ("nearest right").
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import defaultdict
from typing import Callable

import torch
from tqdm.auto import tqdm

from film_pip.data import PlanDataset
from film_pip.models.pipeline_pip import PIPPipeline, split_sentences


def _held_out(text: str, share: float) -> bool:
    return int(hashlib.sha1(text.encode()).hexdigest()[:8], 16) < share * 0xFFFFFFFF


def _geometry(pipe: PIPPipeline, canonical: list[str]) -> tuple[int, int, dict[str, int]]:
    """(edge tokens, tokens per sentence, sentences per canonical text) of the canonical phrasings, which
    must all have edge + per x sentences tokens."""
    distinct = list(dict.fromkeys(canonical))
    _, mask = pipe.embed_instructions(distinct)
    lengths = mask.sum(1).tolist()
    counts = {t: len(split_sentences(t)) for t in distinct}
    by_count = {counts[t]: int(n) for t, n in zip(distinct, lengths)}
    if len(by_count) == 1:
        (k, n), = by_count.items()
        edge = 2 if n > 2 and (n - 2) % k == 0 else 0
        per = (n - edge) // k
    else:
        (k1, n1), (k2, n2) = sorted(by_count.items())[:2]
        per = (n2 - n1) // (k2 - k1)
        edge = n1 - per * k1
    for t, n in zip(distinct, lengths):
        if n != edge + per * counts[t]:
            raise ValueError(f"phrasing reader: the canonical phrasing {t!r} has {int(n)} tokens, not "
                             f"{edge} + {per} x {counts[t]}; its sentences must all have the same length")
    return edge, per, counts


def _batches(pipe: PIPPipeline, texts: list[str], targets: list[str]):
    tokens, mask = pipe.embed_instructions(texts)
    ids, counts = pipe.sentence_ids(texts)
    goal, goal_mask = pipe.embed_instructions(targets)
    return tokens, ids[:, : tokens.shape[1]], mask, counts, goal, goal_mask


def _evaluate(pipe: PIPPipeline, pairs: list[tuple[str, str]], variance: float) -> dict:
    """Relative error and nearest-right share over held-out (instruction, canonical) pairs."""
    reader = pipe.phrasing_reader
    reader.eval()
    by_count: dict[int, list[str]] = defaultdict(list)
    for c in dict.fromkeys(c for _, c in pairs):
        by_count[len(split_sentences(c))].append(c)
    candidates = {k: pipe.embed_instructions(cs)[0] for k, cs in by_count.items()}
    err = n = right = 0.0
    with torch.no_grad():
        for start in range(0, len(pairs), 256):
            chunk = pairs[start: start + 256]
            tokens, ids, mask, counts, goal, goal_mask = _batches(pipe, [t for t, _ in chunk], [c for _, c in chunk])
            out, out_mask = reader(tokens, ids, mask, counts)
            err += float(((out - goal[:, : out.shape[1]]) ** 2).sum(-1)[out_mask].sum())
            n += float(out_mask.sum())
            for (_, c), o, m in zip(chunk, out, out_mask):
                k = len(split_sentences(c))
                cand = candidates[k][:, : int(m.sum())]
                best = int(((cand - o[m][None]) ** 2).sum((1, 2)).argmin())
                right += by_count[k][best] == c
    reader.train()
    return {"relative_error": round(err / max(n, 1) / pipe.text_encoder.token_dim / variance, 4),
            "nearest_right_pct": round(100 * right / max(len(pairs), 1), 2), "held_out_instructions": len(pairs)}


def distill_phrasing_reader(pipe: PIPPipeline, dataset: PlanDataset, steps: int, batch_size: int, lr: float,
                            seed: int, log: Callable[[str], None] = print, progress: bool = True,
                            held_out_share: float = 0.03) -> dict:
    """Fit ``pipe.phrasing_reader`` to the dataset's canonical phrasings; returns the held-out figures."""
    started = time.perf_counter()
    reader = pipe.phrasing_reader
    if reader is None:
        raise ValueError("train.phrasing_reader_steps needs a phrasing reader: set model.phrasing_reader_layers")
    pairs = [(t, c) for t, c in zip(dataset.instructions, dataset.instruction_canonical or []) if c]
    if not pairs:
        raise ValueError("train.phrasing_reader_steps: this world gives no canonical phrasing of its "
                         "training instructions")
    edge, per, counts = _geometry(pipe, [c for _, c in pairs])
    reader.set_geometry(edge, per)
    matched = [(t, c) for t, c in pairs if len(split_sentences(t)) == counts[c]]
    if len(matched) < len(pairs):
        log(f"phrasing reader: {len(pairs) - len(matched)} of {len(pairs)} instructions have another number "
            "of sentences than their canonical phrasing; left out")
    train = [p for p in matched if not _held_out(p[0], held_out_share)]
    held = [p for p in matched if _held_out(p[0], held_out_share)]
    buckets: dict[int, list[tuple[str, str]]] = defaultdict(list)
    for p in train:
        buckets[counts[p[1]]].append(p)
    sizes = torch.tensor([len(b) for b in buckets.values()], dtype=torch.float)
    keys = list(buckets)
    goal, goal_mask = pipe.embed_instructions(list(dict.fromkeys(c for _, c in matched)))
    variance = float(goal[goal_mask].var(0).mean())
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
        bucket = buckets[keys[int(torch.multinomial(sizes, 1, generator=gen))]]
        idx = torch.randint(0, len(bucket), (batch_size,), generator=gen).tolist()
        tokens, ids, mask, cnt, goal, goal_mask = _batches(pipe, [bucket[i][0] for i in idx], [bucket[i][1] for i in idx])
        out, out_mask = reader(tokens, ids, mask, cnt)
        loss = ((out - goal[:, : out.shape[1]]) ** 2)[out_mask].mean() / variance
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(reader.parameters(), 1.0)
        opt.step()
        sched.step()
        bar.set_postfix(loss=f"{loss.item():.4f}")
        if held and ((step + 1) % every == 0 or step + 1 == steps):
            figures = {"step": step + 1, "loss": round(loss.item(), 5), **_evaluate(pipe, held, variance)}
            curve.append(figures)
            log("phrasing reader: " + ", ".join(f"{k} {v}" for k, v in figures.items()))
    reader.eval()
    pipe.forget_rewrites()
    return {"phrasing_reader_steps": steps, "edge_tokens": edge, "tokens_per_sentence": per,
            "training_instructions": len(train), "wall_seconds": round(time.perf_counter() - started, 1),
            "curve": curve}
