"""What the Kuka planner reads: the visible constraint sentences, or their one-hot tokens."""

from __future__ import annotations

from adapters.kuka.episodes import COLOURS


def onehot_token(top: str, bottom: str) -> str:
    """One word per ordered pair ("greenonred"): a bag of these still says which cube is on which."""
    return f"{top}on{bottom}"


ONEHOT_VOCABULARY = ["free"] + [f"{c} cube" for c in COLOURS] + [
    onehot_token(t, b) for t in COLOURS for b in COLOURS if t != b]


def planner_text(sentences: list[str], constraints: list[tuple[str, str]], kind: str) -> str:
    """``kind`` = language: the sentences joined; onehot: the constraints' tokens."""
    if kind == "onehot":
        return " ".join(onehot_token(t, b) for t, b in constraints)
    return " ".join(sentences)
