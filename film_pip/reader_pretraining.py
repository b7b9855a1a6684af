"""``train.reader_pretrain_steps``: the text reader learns to tell roles before the planner trains.

Trained end to end, the reader gets its signal only through the painted plan, and a planner that
reads dozens of phrasings took thousands of steps to ground any (the Kuka learning curves in
RESULTS). The world labels some words of each training instruction with their role in the plan
as a class per word (Kuka: the colour word's colour and whether it is the top cube, taken from the
constraint the sentence was written for). A linear head on the reader's output is fitted to those
classes, token by token, on the frozen encoder's states; the head is dropped and the planner then
trains with the reader as usual. The class holds the word's identity as well as its role: fitted to
the role alone, the reader gave "red" and "green" on top the same state (cosine 0.98), and the
planner could no longer tell which cube to move.
"""

from __future__ import annotations

from typing import Callable

import torch
from tqdm.auto import tqdm

from film_pip.data import PlanDataset
from film_pip.models.pipeline_pip import PIPPipeline


def token_roles(pipe: PIPPipeline, texts: list[str], spans: list[list]) -> torch.Tensor:
    """(B, L) class targets over ``encode_instructions``' tokens: the class of a token inside a labelled
    span, -1 elsewhere."""
    offsets = pipe.text_encoder.token_offsets(texts)
    length = max(len(o) for o in offsets)
    out = torch.full((len(texts), length), -1, dtype=torch.long)
    for i, (tokens, labelled) in enumerate(zip(offsets, spans)):
        for j, (a, b) in enumerate(tokens):
            for start, end, role in labelled:
                if b > a and a < end and b > start:
                    out[i, j] = int(role)
    return out


def pretrain_reader(pipe: PIPPipeline, dataset: PlanDataset, steps: int, batch_size: int, lr: float,
                    seed: int, log: Callable[[str], None] = print, progress: bool = True) -> dict:
    """Fit the reader (and a throw-away head) to the dataset's role labels; returns the last accuracies."""
    if pipe.instruction_reader is None:
        raise ValueError("train.reader_pretrain_steps needs a text reader: set model.text_reader_layers")
    if pipe.model_cfg.sentence_tokens:
        raise ValueError("train.reader_pretrain_steps does not go with model.sentence_tokens")
    labelled = [i for i, r in enumerate(dataset.instruction_roles or []) if r]
    if not labelled:
        raise ValueError("train.reader_pretrain_steps: this world labels no roles in its instructions")
    texts = [dataset.instructions[i] for i in labelled]
    spans = [dataset.instruction_roles[i] for i in labelled]  # type: ignore[index]
    reader = pipe.instruction_reader
    classes = 1 + max(int(r) for labelled_spans in spans for _, _, r in labelled_spans)
    head = torch.nn.Linear(reader.config.width, classes)
    opt = torch.optim.AdamW([*reader.parameters(), *head.parameters()], lr=lr)
    gen = torch.Generator().manual_seed(seed)
    reader.train()
    seen = right = 0
    for step in tqdm(range(steps), desc="text reader", disable=not progress, dynamic_ncols=True):
        idx = torch.randint(0, len(texts), (batch_size,), generator=gen).tolist()
        batch = [texts[i] for i in idx]
        tokens, mask = pipe.encode_instructions(batch)
        target = token_roles(pipe, batch, [spans[i] for i in idx])[:, : tokens.shape[1]]
        target = torch.nn.functional.pad(target, (0, tokens.shape[1] - target.shape[1]), value=-1)
        logits = head(pipe.read_instructions(tokens, mask))
        keep = target >= 0
        loss = torch.nn.functional.cross_entropy(logits[keep], target[keep])
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if step >= steps - 50:
            seen += int(keep.sum())
            right += int((logits[keep].argmax(-1) == target[keep]).sum())
    result = {"reader_pretrain_steps": steps, "classes": classes,
              "role_accuracy_last_50_steps": round(100 * right / max(seen, 1), 2), "labelled_instructions": len(texts)}
    log("text reader pretrained: " + ", ".join(f"{k} {v}" for k, v in result.items()))
    return result
