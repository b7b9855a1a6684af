"""PIP training states for the Kuka world, from the scripted expert played kinematically.

Physics is only needed to check a plan. For training, a placed cube is put where psi puts it (on
its support, centred, one cube up) with a few millimetres of noise, so thousands of episodes take
seconds. One state per pick-and-place: the canvas before the move, the sentences the planner sees
(one in ``single`` mode, all in ``multi``), the path from the cube to pick to the cube to place it
on (4-connected, canonical), and the goal: the place cube's cells.
"""

from __future__ import annotations

import random

import numpy as np
from tqdm.auto import tqdm

from adapters.kuka.canvas import SIZE, cell_of, footprint, label_canvas
from adapters.kuka.episodes import CUBE, generate_episode
from adapters.kuka.expert import is_clear, next_pair
from adapters.kuka.instructions import planner_text
from adapters.kuka.metric import satisfied
from film_pip.data import DatasetBuilder, PlanDataset
from film_pip.grid import canonical_path
from film_pip.types import SPECIAL_LABELS

TASKS = ("stack", "rearrange")
MODES = ("single", "multi")


def _place(blocks: dict, top: str, bottom: str, rng: random.Random) -> None:
    """Set ``top`` on ``bottom`` as psi does, give or take a few millimetres."""
    bx, by, bz = blocks[bottom]
    blocks[top] = (bx + rng.uniform(-0.004, 0.004), by + rng.uniform(-0.004, 0.004), bz + CUBE)


def _start(episode) -> dict:
    return {n: (x, y, CUBE / 2) for n, (x, y) in episode.blocks.items()}


def expert_states(episode, rng: random.Random, text_kind: str, ties: str = "colour"):
    """(blocks, visible constraints, visible sentences, pick, place) before each expert move."""
    blocks = _start(episode)
    sentence = dict(zip(episode.constraints, episode.instructions))
    for top, bottom in episode.order(ties):
        visible = list(episode.constraints) if episode.mode == "multi" else [(top, bottom)]
        yield dict(blocks), visible, [sentence[c] for c in visible], top, bottom
        _place(blocks, top, bottom, rng)


def _expert_finishes(order: list, blocks: dict, moves_left: int, rng: random.Random) -> bool:
    """Whether the expert's ``next_pair`` satisfies every constraint within ``moves_left`` moves."""
    blocks = dict(blocks)
    for _ in range(moves_left):
        if satisfied(order, blocks) == len(order):
            return True
        top, bottom = next_pair(order, blocks)
        if not (is_clear(blocks, top) and is_clear(blocks, bottom)):
            return False
        _place(blocks, top, bottom, rng)
    return satisfied(order, blocks) == len(order)


def recovery_state(episode, rng: random.Random, ties: str = "colour", tries: int = 20):
    """(blocks, pick, place) one wrong pick-and-place off the expert's states, multi mode.

    The planner, played on the fly, sometimes sets a cube on the wrong one (a pair's top on the other
    pair's bottom, two roles swapped) and never saw such a scene in training. The wrong move is drawn
    from every move between two clear cubes but the expert's; kept only where the expert still
    finishes within the episode's move budget, so the label is always a move that leads somewhere.
    """
    order = episode.order(ties)
    budget = 2 * len(episode.constraints)
    for _ in range(tries):
        blocks = _start(episode)
        k = rng.randrange(len(order))
        for top, bottom in order[:k]:
            _place(blocks, top, bottom, rng)
        clear = [n for n in sorted(blocks) if is_clear(blocks, n)]
        wrong = [(a, b) for a in clear for b in clear if a != b and (a, b) != order[k]]
        _place(blocks, *rng.choice(wrong), rng)
        if satisfied(order, blocks) < len(order) and _expert_finishes(order, blocks, budget - k - 1, rng):
            return (blocks, *next_pair(order, blocks))
    return None


def _add_state(builder: DatasetBuilder, blocks: dict, sentences: list, visible: list, top: str, bottom: str,
               text_kind: str) -> None:
    labels, names = label_canvas(blocks)
    start, end = cell_of(*blocks[top][:2]), cell_of(*blocks[bottom][:2])
    path = np.zeros((SIZE, SIZE), np.uint8)
    for cell in canonical_path(np.ones((SIZE, SIZE), bool), start, end) or [start]:
        path[cell] = 1
    for cell in footprint(*blocks[top][:2]):
        path[cell] = 1
    goal = np.zeros((SIZE, SIZE), np.float32)
    for cell in footprint(*blocks[bottom][:2]):
        goal[cell] = 1.0
    builder.add(labels, names, planner_text(sentences, visible, text_kind), path, goal)


def training_set(world, data, log=print, progress: bool = True) -> PlanDataset:
    """The expert's states of ``data.episodes`` episodes, plus ``data.offpath_states`` recovery states
    per multi-mode episode."""
    c = world.config
    builder = DatasetBuilder(list(SPECIAL_LABELS))
    rng = random.Random(data.seed)
    recovered = 0
    for i in tqdm(range(data.episodes), desc="kuka states", disable=not progress, dynamic_ncols=True):
        task = c.train_tasks[i % len(c.train_tasks)]
        mode = MODES[(i // len(c.train_tasks)) % 2]
        ep = generate_episode(task, mode, i, data.seed, "simple")
        for blocks, visible, sentences, top, bottom in expert_states(ep, rng, c.instructions, c.expert_order):
            _add_state(builder, blocks, sentences, visible, top, bottom, c.instructions)
        for _ in range(data.offpath_states if mode == "multi" else 0):
            state = recovery_state(ep, rng, c.expert_order)
            if state is not None:
                recovered += 1
                _add_state(builder, state[0], list(ep.instructions), list(ep.constraints), *state[1:], c.instructions)
    if data.offpath_states:
        log(f"kuka states: {recovered} recovery states after a wrong move")
    return builder.build()
