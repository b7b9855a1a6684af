"""PIP training states for the Kuka world, from the scripted expert played kinematically.

Physics is only needed to check a plan. For training, a placed cube is put where psi puts it (on
its support, centred, one cube up) with a few millimetres of noise, so thousands of episodes take
seconds. One state per pick-and-place: the canvas before the move, the sentences the planner sees
(one in ``single`` mode, all in ``multi``), the path from the cube to pick to the cube to place it
on (4-connected, canonical), and the goal: the place cube's cells, or the 2 x 2 cells of the table
spot where the expert sets a misplaced cube down.
"""

from __future__ import annotations

import dataclasses
import random
from collections.abc import Iterator

import numpy as np
from tqdm.auto import tqdm

from adapters.kuka.canvas import SIZE, cell_of, footprint, label_canvas, label_name
from adapters.kuka.episodes import CUBE, generate_episode
from adapters.kuka.expert import TABLE, is_clear, next_move, table_spot
from adapters.kuka.grammar import grammar_instruction
from adapters.kuka.instructions import canonical_text, planner_text, role_spans
from adapters.kuka.metric import satisfied
from film_pip.data import DatasetBuilder, PlanDataset
from film_pip.grid import canonical_path
from film_pip.types import SPECIAL_LABELS


def _place(blocks: dict, top: str, bottom: str | None, rng: random.Random) -> None:
    """Set ``top`` on ``bottom`` as psi does, give or take a few millimetres; on the table spot the
    expert picks where ``bottom`` is ``TABLE``."""
    if bottom is TABLE:
        (bx, by), bz = table_spot(blocks, top), -CUBE / 2
    else:
        bx, by, bz = blocks[bottom]
    blocks[top] = (bx + rng.uniform(-0.004, 0.004), by + rng.uniform(-0.004, 0.004), bz + CUBE)


def with_grammar(episode, share: float, rng: random.Random):
    """``episode`` with each sentence, at ``share`` odds, drawn from the instruction grammar instead."""
    if share <= 0:
        return episode
    sentences = [grammar_instruction(t, b, rng) if rng.random() < share else s
                 for (t, b), s in zip(episode.constraints, episode.instructions)]
    return dataclasses.replace(episode, instructions=sentences)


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


def _expert_moves(order: list, blocks: dict, moves_left: int, rng: random.Random) -> list | None:
    """(blocks, cube, support) before each of the expert's ``next_move`` moves from ``blocks`` until
    every constraint holds; None if that takes more than ``moves_left`` moves."""
    blocks, states = dict(blocks), []
    for _ in range(moves_left):
        if satisfied(order, blocks) == len(order):
            return states
        top, bottom = next_move(order, blocks)
        if not is_clear(blocks, top) or (bottom is not TABLE and not is_clear(blocks, bottom)):
            return None
        states.append((dict(blocks), top, bottom))
        _place(blocks, top, bottom, rng)
    return states if satisfied(order, blocks) == len(order) else None


def recovery_states(episode, rng: random.Random, ties: str = "colour", tries: int = 20) -> list:
    """[(blocks, pick, place)]: the expert's way back after one wrong pick-and-place, multi mode.

    The planner, played on the fly, sometimes sets a cube on the wrong one (a pair's top on the other
    pair's bottom, a bottom on the other pair's bottom, two roles swapped) and never saw such a scene
    in training. The wrong move is drawn from every move between two clear cubes but the expert's;
    its states are kept only where the expert (``next_move``: onto the right cube, or down on the
    table first) still finishes within the episode's move budget. Empty if no draw does.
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
        if satisfied(order, blocks) < len(order):
            states = _expert_moves(order, blocks, budget - k - 1, rng)
            if states:
                return states
    return []


def expert_paint(blocks: dict, top: str, bottom: str | None) -> tuple[np.ndarray, np.ndarray]:
    """The plan of moving ``top`` onto ``bottom`` (``TABLE``: the expert's table spot): the path from the
    cube to the place, 4-connected and canonical, over the cube's cells; the goal on the place's cells."""
    place_xy = table_spot(blocks, top) if bottom is TABLE else blocks[bottom][:2]
    start, end = cell_of(*blocks[top][:2]), cell_of(*place_xy)
    path = np.zeros((SIZE, SIZE), np.uint8)
    for cell in canonical_path(np.ones((SIZE, SIZE), bool), start, end) or [start]:
        path[cell] = 1
    for cell in footprint(*blocks[top][:2]):
        path[cell] = 1
    goal = np.zeros((SIZE, SIZE), np.float32)
    for cell in footprint(*place_xy):
        goal[cell] = 1.0
    return path, goal


def _add_state(builder: DatasetBuilder, blocks: dict, sentences: list, visible: list, top: str,
               bottom: str | None, text_kind: str) -> None:
    labels, names = label_canvas(blocks)
    path, goal = expert_paint(blocks, top, bottom)
    roles = role_spans(sentences, visible) if text_kind == "language" else None
    canonical = canonical_text(visible) if text_kind == "language" else None
    builder.add(labels, names, planner_text(sentences, visible, text_kind), path, goal, roles, canonical)


def training_draw(c, i: int) -> tuple[str, str]:
    """(task, mode) of training episode ``i``: the tasks in turn, each with every mode in turn."""
    return c.train_tasks[i % len(c.train_tasks)], c.train_modes[(i // len(c.train_tasks)) % len(c.train_modes)]


def training_set(world, data, log=print, progress: bool = True) -> PlanDataset:
    """The expert's states of ``data.episodes`` episodes, plus, ``data.offpath_states`` times per
    multi-mode episode, the expert's states back from one wrong move. ``data.instruction_grammar`` of
    the sentences come from the instruction grammar (drawn from their own generator, so the states and
    every other draw stay as they are without it)."""
    c = world.config
    builder = DatasetBuilder(list(SPECIAL_LABELS))
    rng = random.Random(data.seed)
    words = random.Random(f"grammar-{data.seed}")
    recovered = 0
    for i in tqdm(range(data.episodes), desc="kuka states", disable=not progress, dynamic_ncols=True):
        task, mode = training_draw(c, i)
        ep = with_grammar(generate_episode(task, mode, i, data.seed, "simple"), data.instruction_grammar, words)
        for blocks, visible, sentences, top, bottom in expert_states(ep, rng, c.instructions, c.expert_order):
            _add_state(builder, blocks, sentences, visible, top, bottom, c.instructions)
        for _ in range(data.offpath_states if mode == "multi" else 0):
            for blocks, top, bottom in recovery_states(ep, rng, c.expert_order):
                recovered += 1
                _add_state(builder, blocks, list(ep.instructions), list(ep.constraints), top, bottom,
                           c.instructions)
    if data.offpath_states:
        log(f"kuka states: {recovered} recovery states after a wrong move")
    return builder.build()


def pick_place_rollouts(world, data, log=print, progress: bool = True) -> Iterator[list]:
    """The offline-RL baselines' data (film_pip/planners/pick_place.py): per episode of ``training_set``'s
    draw, the expert's moves as (the planner's view, the cube picked, the cube it goes on or None for the
    table), and, ``data.offpath_states`` times per multi-mode episode, the expert's way back from one wrong
    move, each its own rollout."""
    c = world.config
    rng = random.Random(data.seed)
    recovered = 0
    for i in tqdm(range(data.episodes), desc="kuka rollouts", disable=not progress, dynamic_ncols=True):
        task, mode = training_draw(c, i)
        ep = generate_episode(task, mode, i, data.seed, "simple")
        yield [(world.view(blocks, sentences, visible), label_name(top), None if bottom is TABLE else label_name(bottom))
               for blocks, visible, sentences, top, bottom in expert_states(ep, rng, c.instructions, c.expert_order)]
        for _ in range(data.offpath_states if mode == "multi" else 0):
            back = recovery_states(ep, rng, c.expert_order)
            recovered += len(back)
            yield [(world.view(blocks, list(ep.instructions), list(ep.constraints)), label_name(top),
                    None if bottom is TABLE else label_name(bottom)) for blocks, top, bottom in back]
    if data.offpath_states:
        log(f"kuka rollouts: {recovered} recovery states after a wrong move")
