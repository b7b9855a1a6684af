"""An instruction grammar for training: many ways to say "put the TOP cube on the BOTTOM cube".

The planner trained on the two templates of ``simple_instruction`` reads those two templates and
nothing else. To read the meaning of an instruction it has to see the same constraint said many ways:
synonyms for the cubes and for the relation, both argument orders ("X on Y" / "Y under X"),
imperative, declarative, wish and question forms, fillers and politeness, and terse forms
("X on Y."). ``data.instruction_grammar`` (``world.instructions_grammar``) draws each training
sentence from here instead of from the two templates, some of the time.

The grammar works on templates with ``{top}`` and ``{bottom}`` colour slots, so it can be listed
whole (``all_templates``) and checked against every evaluation phrasing: no sentence that a test set
holds (``HELD_OUT``, normalised for case, spacing and punctuation) is ever produced. Relation words may
overlap with the test sets; whole sentences may not.
"""

from __future__ import annotations

import itertools
import random
import re
from collections.abc import Iterable, Iterator
from functools import lru_cache

from adapters.kuka.phrasings import COMPLEX_BELOW, COMPLEX_ON_TOP, DEV_BELOW, DEV_ON_TOP

# how a cube is named; {c} is its colour
NOUNS = ["the {c} cube", "{c} cube", "the {c} block", "{c} block", "{c}", "the {c} one", "the {c}",
         "the {c} box", "that {c} cube", "the {c} piece"]
# X REL Y with X on top
ON = ["on", "onto", "on top of", "atop", "upon", "over", "above", "on to", "on the top of", "right on top of",
      "up on", "down on", "down onto", "up onto"]
# Y REL X with Y at the bottom
UNDER = ["under", "underneath", "beneath", "below", "right under", "down below", "underneath of"]
MOVE = ["put", "place", "set", "stack", "move", "lay", "drop", "position", "rest", "pile", "lower",
        "bring", "transfer", "stick", "get", "carry"]
PICK = ["pick up", "take", "grab", "lift", "grasp", "get", "pick", "collect", "seize"]
SLIDE = ["put", "place", "set", "slide", "move", "position", "keep", "leave", "have"]
# declarative: TOP <BE> ON BOTTOM
TOP_IS = ["goes", "belongs", "should go", "has to go", "must go", "needs to go", "should be", "ends up",
          "sits", "rests", "should sit", "should rest", "is", "will be", "must be", "has to sit",
          "needs to be", "ought to be", "stays", "gets stacked"]
# declarative: BOTTOM <BE> UNDER TOP
BOTTOM_IS = ["should be", "goes", "belongs", "must be", "needs to be", "is", "stays", "sits",
             "ends up", "will be", "has to be", "remains", "ought to be", "should stay", "lies"]
# BOTTOM <SUPPORTS> TOP
SUPPORTS = ["supports", "holds", "carries", "bears", "holds up", "should support", "should hold",
            "must carry", "will hold", "props up"]
# TOP <IS SUPPORTED BY> BOTTOM
SUPPORTED_BY = ["is supported by", "rests on", "should be held by", "is carried by", "is held up by",
                "leans on", "should be supported by"]
# BOTTOM <IS TOPPED BY> TOP
TOPPED = ["is topped by", "is topped with", "gets covered by", "should be covered with",
          "is capped by", "is crowned by"]
BASE = ["the base for", "the base of", "the foundation for", "the bottom of", "the support for",
        "the stand for", "the base under", "the bottom piece for"]
WISH = ["I want", "I'd like", "I need", "we want", "we need", "I would like", "my goal is",
        "the goal is", "I wish to have", "I'd love"]
ASK = ["can you", "could you", "would you", "will you", "could you please", "can you please",
       "would you kindly", "would you be so kind as to"]
PREFIX = ["", "now ", "next, ", "then ", "okay, ", "alright, ", "first, ", "so, ", "hey, ", "robot, "]
COMMAND_PREFIX = PREFIX + ["please ", "kindly ", "go ahead and ", "now please "]
SUFFIX = ["", " please", " now", " for me", ", thanks", " carefully", ", if you can", " next",
          " thank you", " gently", " right away", ", ok"]
STACK_WORDS = ["a stack", "a tower", "a pile", "a little tower", "a two-cube stack"]


def _constructions() -> Iterator[tuple[str, str, list[str]]]:
    """(name, kind, frames): frames with {T} / {B} noun slots; kind: command, statement, terse or wish."""
    yield "put on", "command", [f"{v} {{T}} {r} {{B}}" for v, r in itertools.product(MOVE, ON)]
    yield "pick and put on", "command", [f"{p} {{T}} and {v} it {r} {{B}}"
                                         for p, v, r in itertools.product(PICK, MOVE, ON)]
    yield "put under", "command", [f"{v} {{B}} {r} {{T}}" for v, r in itertools.product(SLIDE, UNDER)]
    yield "build", "command", [f for s in STACK_WORDS for f in (
        f"make {s} with {{T}} on {{B}}", f"build {s} of {{T}} over {{B}}", f"make {s} with {{B}} under {{T}}")]
    yield "make the base", "command", [f for base in BASE for f in (f"make {{B}} {base} {{T}}",
                                                                    f"use {{B}} as {base} {{T}}")]
    yield "is the base", "statement", [f for base in BASE for f in (f"{{B}} is {base} {{T}}",
                                                                    f"{{B}} should be {base} {{T}}")]
    yield "top is on", "statement", [f"{{T}} {be} {r} {{B}}" for be, r in itertools.product(TOP_IS, ON)]
    yield "bottom is under", "statement", [f"{{B}} {be} {r} {{T}}" for be, r in itertools.product(BOTTOM_IS, UNDER)]
    yield "supports", "statement", [f"{{B}} {s} {{T}}" for s in SUPPORTS]
    yield "supported by", "statement", [f"{{T}} {s} {{B}}" for s in SUPPORTED_BY]
    yield "topped", "statement", [f"{{B}} {s} {{T}}" for s in TOPPED]
    yield "both named", "statement", ["{B} at the bottom, {T} on top", "{T} on top and {B} below",
                                      "{B} with {T} on top", "{B} with {T} on it", "{T} up, {B} down"]
    yield "needs", "statement", ["{T} needs {B} under it", "{T} wants {B} beneath it", "{B} needs {T} on it",
                                 "{B} gets {T} on top", "{T} needs to have {B} below it",
                                 "{B} should have {T} on top of it", "{B} must get {T} on it"]
    yield "roles", "statement", ["let {B} be the bottom and {T} the top", "{T} is the top and {B} is the bottom",
                                 "{B} is the lower one and {T} the upper one", "{T} goes up top, {B} stays below",
                                 "{T} above, {B} below", "{B} at the base, {T} above it",
                                 "the top is {T}, the bottom is {B}", "{B} first, then {T} on it"]
    yield "so that", "command", [f"{v} {{T}} so {that}it {be} {r} {{B}}" for v in ("move", "place", "put", "set")
                                 for that in ("", "that ") for be in ("is", "sits", "lies", "ends up")
                                 for r in ("on", "on top of", "onto")]
    yield "cover", "command", [f"{v} {{B}} with {{T}}" for v in ("top", "cover", "cap", "crown", "top off")]
    yield "terse on", "terse", [f"{{T}} {r} {{B}}" for r in ON]
    yield "terse under", "terse", [f"{{B}} {r} {{T}}" for r in UNDER]
    yield "wish", "wish", ([f"{{T}} {r} {{B}}" for r in ON[:5]] + [f"{{B}} {r} {{T}}" for r in UNDER[:4]]
                           + [f"you to {v} {{T}} {r} {{B}}" for v, r in itertools.product(MOVE[:6], ON[:6])])


@lru_cache(maxsize=1)
def constructions() -> tuple[tuple[str, str, tuple[str, ...]], ...]:
    return tuple((name, kind, tuple(dict.fromkeys(fr))) for name, kind, fr in _constructions())


def normalise(sentence: str) -> str:
    """Case, spacing and punctuation removed: what makes two sentences the same for the disjointness rule."""
    return " ".join(re.findall(r"[a-z0-9']+", sentence.lower().replace("’", "'")))


def _slot(template: str) -> str:
    return template.replace("{top}", "TOPC").replace("{bottom}", "BOTTOMC")


# every phrasing an evaluation uses: the Table 3 CI set and the paraphrases that settings are chosen on
HELD_OUT = frozenset(normalise(_slot(t)) for t in COMPLEX_ON_TOP + COMPLEX_BELOW + DEV_ON_TOP + DEV_BELOW)


def _sentence(kind: str, frame: str, top_noun: str, bottom_noun: str, prefix: str, suffix: str,
              ask: str | None, wish: str | None) -> str:
    body = frame.replace("{T}", top_noun).replace("{B}", bottom_noun)
    if kind == "command" and ask is not None:
        text, end = f"{ask} {body}{suffix}", "?"
    elif kind == "wish":
        text, end = f"{wish} {body}{suffix}", "."
    elif kind == "terse":
        text, end = body + suffix, "."
    else:
        text, end = f"{prefix}{body}{suffix}", "."
    return text + end


def _templates_of(kind: str, frame: str, nouns: Iterable[tuple[str, str]] | None = None) -> Iterator[str]:
    """Every template one frame yields, over nouns, fillers and (for commands) question forms."""
    asks: list[str | None] = [None] + ASK if kind == "command" else [None]
    wishes: list[str | None] = WISH if kind == "wish" else [None]
    prefixes = {"command": COMMAND_PREFIX, "statement": PREFIX}.get(kind, [""])
    pairs = list(itertools.product(NOUNS, NOUNS)) if nouns is None else list(nouns)
    for (tn, bn), pre, suf, ask, wish in itertools.product(pairs, prefixes, SUFFIX, asks, wishes):
        if ask is not None and pre:
            continue
        yield _sentence(kind, frame, tn.format(c="{top}"), bn.format(c="{bottom}"), pre, suf, ask, wish)


def frames() -> tuple[tuple[str, str], ...]:
    """Every (kind, frame) of every construction."""
    return tuple((kind, f) for _, kind, fr in constructions() for f in fr)


def all_templates(only: Iterable[tuple[str, str]] | None = None) -> Iterator[str]:
    """The grammar's whole output (or that of the frames ``only``) as templates with {top} and {bottom},
    held-out sentences left out."""
    for kind, frame in frames() if only is None else only:
        for t in _templates_of(kind, frame):
            if normalise(_slot(t)) not in HELD_OUT:
                yield t


def sample_template(rng: random.Random) -> str:
    """One template drawn from the grammar: a construction uniformly (so the many verb x relation frames
    of "put X on Y" do not crowd out "Y supports X"), a frame of it, then its nouns, fillers and form."""
    _, kind, options = rng.choice(constructions())
    frame = rng.choice(options)
    while True:
        ask = rng.choice([None, None] + ASK) if kind == "command" else None
        pre = rng.choice({"command": COMMAND_PREFIX, "statement": PREFIX}.get(kind, [""])) if ask is None else ""
        t = _sentence(kind, frame, rng.choice(NOUNS).format(c="{top}"), rng.choice(NOUNS).format(c="{bottom}"),
                      pre, rng.choice(SUFFIX), ask, rng.choice(WISH) if kind == "wish" else None)
        if normalise(_slot(t)) not in HELD_OUT:
            return t


def grammar_instruction(top: str, bottom: str, rng: random.Random) -> str:
    text = sample_template(rng).format(top=top, bottom=bottom)
    return text[0].upper() + text[1:]


def frames_producing(sentence_template: str) -> list[tuple[str, str]]:
    """The frames whose output, without the held-out filter, holds this template (exhaustive: every frame
    and noun pair whose words the template contains, then every filler and form around them)."""
    target = normalise(_slot(sentence_template))
    words = set(target.split())
    found = []
    for kind, frame in frames():
        if not set(normalise(frame.replace("{T}", " ").replace("{B}", " ")).split()) <= words:
            continue
        for tn, bn in itertools.product(NOUNS, NOUNS):
            top, bottom = tn.format(c="{top}"), bn.format(c="{bottom}")
            if normalise(_slot(frame.replace("{T}", top).replace("{B}", bottom))) not in target:
                continue
            if any(normalise(_slot(t)) == target for t in _templates_of(kind, frame, [(tn, bn)])):
                found.append((kind, frame))
                break
    return found
