"""What the Kuka planner reads: the visible constraint sentences, or their one-hot tokens."""

from __future__ import annotations

import re

from adapters.kuka.episodes import COLOURS
from adapters.kuka.phrasings import simple_instruction


def onehot_token(top: str, bottom: str) -> str:
    """One word per ordered pair ("greenonred"): a bag of these still says which cube is on which."""
    return f"{top}on{bottom}"


ONEHOT_VOCABULARY = ["free"] + [f"{c} cube" for c in COLOURS] + [
    onehot_token(t, b) for t in COLOURS for b in COLOURS if t != b]


INNER_BREAK = re.compile(r"[.!?]+\s+(?=\S)")


def finished(sentence: str) -> str:
    """The sentence with a full stop where it ends without . ! or ?: joined, "red on blue" and "green on
    red" stay two sentences. One constraint is one sentence, so a break inside it ("Take red. Put it on
    blue.") becomes a comma: the planner counts the constraints by the sentences it reads."""
    sentence = INNER_BREAK.sub(", ", sentence.strip())
    return sentence if sentence[-1:] in ".!?" else sentence + "."


def planner_text(sentences: list[str], constraints: list[tuple[str, str]], kind: str) -> str:
    """``kind`` = language: the sentences joined; onehot: the constraints' tokens."""
    if kind == "onehot":
        return " ".join(onehot_token(t, b) for t, b in constraints)
    return " ".join(finished(s) for s in sentences)


def canonical_text(constraints: list[tuple[str, str]]) -> str:
    """The constraints in the phrasing the SI planner was trained on, one sentence each in their order:
    what ``model.phrasing_reader_layers`` learns to write for any phrasing of them."""
    return planner_text([simple_instruction(t, b, 0) for t, b in constraints], constraints, "language")


def role_spans(sentences: list[str], constraints: list[tuple[str, str]]) -> list[tuple[int, int, int]]:
    """Where ``planner_text`` joins ``sentences``: the character span of each colour word with its class,
    the colour and its role in its own sentence's constraint (2 x colour index, + 1 for the top cube).
    A training label taken from the constraint the sentence was written for, never read out of the
    sentence (``train.reader_pretrain_steps``). The colour is in the class so that the reader keeps it:
    taught the role alone, it mapped "red" and "green" on top to the same state."""
    spans, offset = [], 0
    for sentence, (top, bottom) in zip(sentences, constraints):
        text = finished(sentence)
        for m in re.finditer(r"[A-Za-z]+", text):
            word = m.group().lower()
            if word in (top, bottom):
                spans.append((offset + m.start(), offset + m.end(), 2 * COLOURS.index(word) + int(word == top)))
        offset += len(text) + 1
    return spans
