"""Kuka block-stacking episodes (docs/worlds.md): the episode line, its checks, and a generator.

Format 1, one JSON object per line::

    {"format": 1, "id": "stack-000001", "task": "stack", "mode": "multi",
     "blocks": {"red": [0.55, -0.15], "green": [0.45, 0.1], "blue": [0.6, 0.2], "yellow": [0.5, -0.25]},
     "constraints": [["green", "red"], ["blue", "green"], ["yellow", "blue"]],
     "instructions": ["Stack green cube on top of red cube.", ...]}

A constraint is [top, bottom]. ``stack`` constraints form one chain (a tower), ``rearrange``
constraints disjoint pairs. A bad line is an ``EpisodeError`` naming the line and the field.
"""

from __future__ import annotations

import json
import random
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from adapters.kuka.grammar import grammar_instruction
from adapters.kuka.phrasings import PARAPHRASES, paraphrase, simple_instruction
from film_pip import episode_files

COLOURS = ("red", "green", "blue", "yellow")
X_RANGE = (0.40, 0.70)
Y_RANGE = (-0.30, 0.30)
MIN_SEPARATION = 0.10
CUBE = 0.05
FORMAT = 1


class EpisodeError(episode_files.EpisodeError):
    """One bad episode: where it came from, the field, and what is wrong."""

    def __init__(self, where: str, field_name: str, message: str):
        self.where, self.field, self.message = where, field_name, message
        super().__init__(f"{where}: field '{field_name}': {message}")


@dataclass
class KukaEpisode:
    id: str
    task: str  # stack | rearrange
    mode: str  # single | multi
    blocks: dict[str, tuple[float, float]]
    constraints: list[tuple[str, str]]  # [top, bottom]
    instructions: list[str] = field(default_factory=list)

    def line(self) -> str:
        return json.dumps({
            "format": FORMAT, "id": self.id, "task": self.task, "mode": self.mode,
            "blocks": {k: [round(v[0], 4), round(v[1], 4)] for k, v in self.blocks.items()},
            "constraints": [list(c) for c in self.constraints], "instructions": list(self.instructions)})

    def order(self, ties: str = "colour") -> list[tuple[str, str]]:
        """The pick-and-place moves that satisfy the constraints: a tower from the bottom up.

        Where several moves are ready (rearrange's disjoint pairs), ``ties`` says which goes first:
        ``colour``, the one whose top cube comes first in ``COLOURS``, a rule that a bag of constraint
        tokens still shows (to a one-hot planner, the listing order is lost, and a target that
        follows it looks like two targets averaged); ``listed``, the one listed first, which a
        sentence encoder with positions can see.
        """
        if ties not in ("colour", "listed"):
            raise ValueError(f"order: ties must be 'colour' or 'listed', got {ties!r}")
        tops = {t for t, _ in self.constraints}
        moves, placed = [], set()
        pending = list(self.constraints)
        while pending:
            ready = [c for c in pending if c[1] not in tops or c[1] in placed]
            move = ready[0] if ties == "listed" else min(
                ready, key=lambda c: COLOURS.index(c[0]) if c[0] in COLOURS else len(COLOURS))
            moves.append(move)
            placed.add(move[0])
            pending.remove(move)
        return moves


def _check_constraints(where: str, task: str, blocks: dict, constraints: list) -> list[tuple[str, str]]:
    if not isinstance(constraints, list) or not constraints:
        raise EpisodeError(where, "constraints", f"expected a list of [top, bottom] pairs, got {constraints!r}"[:120])
    out = []
    for i, c in enumerate(constraints):
        if not (isinstance(c, (list, tuple)) and len(c) == 2 and all(isinstance(b, str) for b in c)):
            raise EpisodeError(where, f"constraints[{i}]", f"expected [top, bottom] colour names, got {c!r}")
        top, bottom = c
        for b in (top, bottom):
            if b not in blocks:
                raise EpisodeError(where, f"constraints[{i}]", f"unknown block {b!r}; the blocks are {sorted(blocks)}")
        if top == bottom:
            raise EpisodeError(where, f"constraints[{i}]", f"{top} cannot be on top of itself")
        out.append((top, bottom))
    tops = [t for t, _ in out]
    bottoms = [b for _, b in out]
    for name, seen in (("on top of two blocks", tops), ("below two blocks", bottoms)):
        dup = next((b for b in seen if seen.count(b) > 1), None)
        if dup:
            raise EpisodeError(where, "constraints", f"they contradict each other: {dup} would be {name}")
    below = dict(out)
    for start in below:  # a cycle (red on green, green on red) can never be built
        cur, steps = start, 0
        while cur in below and steps <= len(below):
            cur, steps = below[cur], steps + 1
        if steps > len(below):
            raise EpisodeError(where, "constraints", f"they contradict each other: a cycle through {start}")
    if task == "stack":
        chain_bottoms = [b for b in bottoms if b not in tops]
        if len(chain_bottoms) != 1:
            raise EpisodeError(where, "constraints", "stack constraints must form one tower")
    elif task == "rearrange":
        if set(tops) & set(bottoms):
            raise EpisodeError(where, "constraints", "rearrange constraints must be disjoint pairs")
    return out


# colour words a user may write; one that names no cube of the scene is an error, not a guess
COLOUR_WORDS = frozenset(COLOURS) | {"purple", "orange", "pink", "black", "white", "brown", "grey", "gray",
                                     "violet", "cyan", "magenta", "turquoise", "indigo", "gold", "silver"}


def _check_sentence(where: str, field_name: str, sentence, constraint: tuple[str, str], blocks: dict) -> None:
    """An instruction must be a sentence that names the two cubes of its constraint and no colour the
    scene lacks. It is not parsed further: which of the two goes on top is for the planner to read."""
    if not isinstance(sentence, str):
        raise EpisodeError(where, field_name, f"expected a sentence, got {sentence!r}")
    if not sentence.strip():
        raise EpisodeError(where, field_name, "empty instruction")
    try:
        episode_files.check_instruction(sentence)
    except ValueError as err:
        raise EpisodeError(where, field_name, str(err)) from None
    words = set(re.findall(r"[a-z]+", sentence.lower()))
    strange = sorted((words & COLOUR_WORDS) - set(blocks))
    if strange:
        raise EpisodeError(where, field_name, f"names {', '.join(strange)}, which no cube of the scene is "
                                              f"(the cubes: {', '.join(sorted(blocks))})")
    missing = [c for c in constraint if c not in words]
    if len(missing) == 2:
        raise EpisodeError(where, field_name, f"{sentence[:60]!r} names neither {constraint[0]} nor "
                                              f"{constraint[1]} (English colour words): not an instruction "
                                              "for this constraint")
    if missing:
        raise EpisodeError(where, field_name, f"names {constraint[1 - constraint.index(missing[0])]} but not "
                                              f"{missing[0]}, the other cube of its constraint {list(constraint)}")


def parse_episode(raw: dict | str, where: str = "episode") -> KukaEpisode:
    if isinstance(raw, str):
        try:
            raw = json.loads(raw)
        except json.JSONDecodeError as err:
            raise EpisodeError(where, "(line)", f"not JSON: {err.msg}") from None
    if not isinstance(raw, dict):
        raise EpisodeError(where, "(line)", "expected a JSON object")
    if raw.get("format") != FORMAT:
        raise EpisodeError(where, "format", f"expected {FORMAT}, got {raw.get('format')!r}")
    for key in ("id", "task", "mode", "blocks", "constraints"):
        if key not in raw:
            raise EpisodeError(where, key, "missing")
    where = f"{where} ({raw['id']})"
    if raw["task"] not in ("stack", "rearrange"):
        raise EpisodeError(where, "task", f"expected stack or rearrange, got {raw['task']!r}")
    if raw["mode"] not in ("single", "multi"):
        raise EpisodeError(where, "mode", f"expected single or multi, got {raw['mode']!r}")
    blocks: dict[str, tuple[float, float]] = {}
    if not isinstance(raw["blocks"], dict) or not raw["blocks"]:
        raise EpisodeError(where, "blocks", "expected a {colour: [x, y]} object")
    for name, xy in raw["blocks"].items():
        if name not in COLOURS:
            raise EpisodeError(where, f"blocks.{name}", f"unknown colour; one of {', '.join(COLOURS)}")
        if not (isinstance(xy, (list, tuple)) and len(xy) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xy)):
            raise EpisodeError(where, f"blocks.{name}", f"expected [x, y] in metres, got {xy!r}")
        x, y = float(xy[0]), float(xy[1])
        if not (X_RANGE[0] <= x <= X_RANGE[1] and Y_RANGE[0] <= y <= Y_RANGE[1]):
            raise EpisodeError(where, f"blocks.{name}", f"({x:.3f}, {y:.3f}) is outside the workspace "
                                                         f"x in {list(X_RANGE)}, y in {list(Y_RANGE)}")
        blocks[name] = (x, y)
    names = list(blocks)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = ((blocks[a][0] - blocks[b][0]) ** 2 + (blocks[a][1] - blocks[b][1]) ** 2) ** 0.5
            if d < MIN_SEPARATION - 1e-9:
                raise EpisodeError(where, f"blocks.{b}", f"overlaps {a}: {d:.3f} m apart, at least {MIN_SEPARATION} needed")
    constraints = _check_constraints(where, raw["task"], blocks, raw["constraints"])
    instructions = raw.get("instructions") or [simple_instruction(t, b) for t, b in constraints]
    if not isinstance(instructions, list) or len(instructions) != len(constraints):
        raise EpisodeError(where, "instructions", "expected one sentence per constraint")
    for i, (sentence, constraint) in enumerate(zip(instructions, constraints)):
        _check_sentence(where, f"instructions[{i}]", sentence, constraint, blocks)
    return KukaEpisode(str(raw["id"]), raw["task"], raw["mode"], blocks, constraints, list(instructions))


def read_episodes(path: str | Path) -> Iterator[KukaEpisode | EpisodeError]:
    """Every line of an episode file: an episode, or the error that names what is wrong with it."""
    for n, line, why in episode_files.text_lines(path):
        if line is None:
            yield EpisodeError(f"{path}:{n}", "(line)", why)
            continue
        try:
            yield parse_episode(line, f"{path}:{n}")
        except EpisodeError as err:
            yield err


def read_templates(path: str | Path) -> list[str]:
    """Phrasings from a file, one a line with {top} and {bottom}; a line without both is an error naming it."""
    out = []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if "{top}" not in line or "{bottom}" not in line or line.replace("{top}", "").replace("{bottom}", "").count("{"):
            raise EpisodeError(f"{path}:{n}", "template", f"{line!r} needs one {{top}} and one {{bottom}} and no other braces")
        out.append(line)
    if not out:
        raise EpisodeError(str(path), "template", "no templates in the file")
    return out


def random_blocks(rng: random.Random, names=COLOURS) -> dict[str, tuple[float, float]]:
    while True:
        pts: list[tuple[float, float]] = []
        for _ in range(200):
            p = (round(rng.uniform(*X_RANGE), 3), round(rng.uniform(*Y_RANGE), 3))
            if all(((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2) ** 0.5 >= MIN_SEPARATION for q in pts):
                pts.append(p)
                if len(pts) == len(names):
                    return dict(zip(names, pts))


def generate_episode(task: str, mode: str, index: int, seed: int, instructions: str = "simple") -> KukaEpisode:
    """One random episode; ``instructions``: simple (both trained templates), complex (the CI set),
    dev (the paraphrases settings are chosen on) or grammar (the training grammar)."""
    rng = random.Random(f"kuka-{task}-{mode}-{seed}-{index}")
    blocks = random_blocks(rng)
    order = list(COLOURS)
    rng.shuffle(order)
    # the same constraints in both modes; single shows them one per pick-and-place, in build order
    if task == "stack":
        constraints = [(order[i + 1], order[i]) for i in range(len(order) - 1)]
    else:
        constraints = [(order[0], order[1]), (order[2], order[3])]
    if instructions in PARAPHRASES:
        sentences = [paraphrase(t, b, rng, instructions) for t, b in constraints]
    elif instructions == "grammar":
        sentences = [grammar_instruction(t, b, rng) for t, b in constraints]
    elif instructions == "simple":
        sentences = [simple_instruction(t, b, rng.randrange(2)) for t, b in constraints]
    else:
        raise ValueError(f"instructions: expected simple, complex, dev or grammar, got {instructions!r}")
    return KukaEpisode(f"{task}-{mode}-{seed}-{index:06d}", task, mode, blocks, constraints, sentences)
