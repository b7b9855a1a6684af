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
from adapters.kuka.instructions import planner_text
from film_pip.data import DatasetBuilder, PlanDataset
from film_pip.grid import canonical_path
from film_pip.types import SPECIAL_LABELS

TASKS = ("stack", "rearrange")
MODES = ("single", "multi")


def expert_states(episode, rng: random.Random, text_kind: str, ties: str = "colour"):
    """(blocks, visible constraints, visible sentences, pick, place) before each expert move."""
    blocks = {n: (x, y, CUBE / 2) for n, (x, y) in episode.blocks.items()}
    sentence = dict(zip(episode.constraints, episode.instructions))
    for k, (top, bottom) in enumerate(episode.order(ties)):
        visible = list(episode.constraints) if episode.mode == "multi" else [(top, bottom)]
        yield dict(blocks), visible, [sentence[c] for c in visible], top, bottom
        bx, by, bz = blocks[bottom]
        jitter = lambda: rng.uniform(-0.004, 0.004)  # noqa: E731
        blocks[top] = (bx + jitter(), by + jitter(), bz + CUBE)


def training_set(world, data, log=print, progress: bool = True) -> PlanDataset:
    c = world.config
    builder = DatasetBuilder(list(SPECIAL_LABELS))
    rng = random.Random(data.seed)
    open_grid = np.ones((SIZE, SIZE), bool)
    for i in tqdm(range(data.episodes), desc="kuka states", disable=not progress, dynamic_ncols=True):
        task = c.train_tasks[i % len(c.train_tasks)]
        mode = MODES[(i // len(c.train_tasks)) % 2]
        ep = generate_episode(task, mode, i, data.seed, "simple")
        for blocks, visible, sentences, top, bottom in expert_states(ep, rng, c.instructions, c.expert_order):
            labels, names = label_canvas(blocks)
            start, end = cell_of(*blocks[top][:2]), cell_of(*blocks[bottom][:2])
            path = np.zeros((SIZE, SIZE), np.uint8)
            for cell in canonical_path(open_grid, start, end) or [start]:
                path[cell] = 1
            for cell in footprint(*blocks[top][:2]):
                path[cell] = 1
            goal = np.zeros((SIZE, SIZE), np.float32)
            for cell in footprint(*blocks[bottom][:2]):
                goal[cell] = 1.0
            builder.add(labels, names, planner_text(sentences, visible, c.instructions), path, goal)
    return builder.build()
