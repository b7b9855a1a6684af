"""The Kuka instruction sets: the two trained templates, the held-out paraphrases of Table 3's CI row,
and the dev paraphrases settings are chosen on. The training grammar (``grammar.py``) never says a
sentence of the held-out sets."""

from __future__ import annotations

import random


def simple_instruction(top: str, bottom: str, variant: int = 0) -> str:
    """The two trained templates: "Stack X on top of Y." and "Stack Y below X."."""
    if variant % 2 == 0:
        return f"Stack {top} cube on top of {bottom} cube."
    return f"Stack {bottom} cube below {top} cube."


# Written once; never used in training (the CI rows of Table 3).
COMPLEX_ON_TOP = [
    "Put the {top} block onto the {bottom} block.",
    "Place the {top} cube so it rests on the {bottom} one.",
    "I want the {top} cube sitting on the {bottom} cube.",
    "Pick up the {top} cube and set it down on top of the {bottom} cube.",
    "The {top} cube goes on the {bottom} cube.",
    "Move {top} onto {bottom}.",
    "Could you lay the {top} block over the {bottom} block?",
    "Set the {top} cube above the {bottom} cube, touching it.",
    "Make a pile with {top} resting on {bottom}.",
    "Grab the {top} cube and drop it on the {bottom} cube.",
]
COMPLEX_BELOW = [
    "The {bottom} cube should end up under the {top} cube.",
    "Have the {bottom} block beneath the {top} block.",
    "Let the {bottom} cube support the {top} cube.",
    "Put {bottom} underneath {top}.",
    "The {bottom} block goes below the {top} block.",
    "I want {bottom} under {top}, stacked.",
    "Make the {bottom} cube the base for the {top} cube.",
    "Keep the {bottom} cube at the bottom with the {top} cube on it.",
    "Use the {bottom} cube as the support of the {top} cube.",
    "Place the {bottom} one underneath the {top} one.",
]


# Written apart from both the CI set and the training grammar, and never reported: the paraphrases
# that checkpoints and settings are chosen on (``--instructions dev``).
DEV_ON_TOP = [
    "Top the {bottom} cube off with the {top} cube.",
    "The {top} cube has to end up resting on the {bottom} cube.",
    "Carefully set {top} down onto {bottom}.",
    "Stack the {top} block upon the {bottom} block, please.",
    "Can you get the {top} cube up on the {bottom} cube?",
    "Move the {top} piece so that it sits on the {bottom} piece.",
    "{top} on {bottom}, thanks.",
    "Place {top} over the {bottom} one.",
]
DEV_BELOW = [
    "The {bottom} cube must hold the {top} cube.",
    "Slide the {bottom} block under the {top} block.",
    "{bottom} goes at the bottom, {top} above it.",
    "Would you put the {bottom} cube beneath {top}?",
    "Keep {bottom} below the {top} cube.",
    "The {top} cube needs the {bottom} cube under it.",
    "Let {bottom} be the bottom and {top} the top.",
    "Have {bottom} carry the {top} block.",
]
PARAPHRASES = {"complex": (COMPLEX_ON_TOP, COMPLEX_BELOW), "dev": (DEV_ON_TOP, DEV_BELOW)}


def paraphrase(top: str, bottom: str, rng: random.Random, kind: str = "complex") -> str:
    """A held-out paraphrase: ``complex`` (Table 3's CI row) or ``dev`` (for choosing settings)."""
    on_top, below = PARAPHRASES[kind]
    pool = on_top if rng.random() < 0.5 else below
    text = rng.choice(pool).format(top=top, bottom=bottom)
    return text[0].upper() + text[1:]
