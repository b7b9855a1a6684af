"""Seeded CompILE episode generators for MO1G and P-MO2G (docs/worlds.md)."""

from __future__ import annotations

import numpy as np

from adapters.compile.episodes import FORMAT, Episode, ObjectSpec
from film_pip.grid import Cell, bfs_distances, canonical_path, chebyshev, compass_direction

VOCABULARY = ["apple", "carrot", "banana", "lettuce", "orange", "tomato", "grapes", "broccoli",
              "strawberry", "cucumber"]

# Training phrasings include the canonical one; the held-out set is never trained on.
MO1G_PHRASINGS = {
    "canonical": ["Go to the {t}."],
    "train": ["Go to the {t}.", "Navigate to the {t}.", "Walk to the {t}.", "Find the {t}.",
              "Move to the {t}.", "Reach the {t}.", "Get to the {t}.", "Please go to the {t}.",
              "Your goal is the {t}.", "Go over to the {t}.", "Take me to the {t}.",
              "Can you walk over to the {t}?"],
    "heldout": ["Head for the {t}.", "I need you at the {t}.", "Make your way to the {t}.",
                "Proceed to the {t}.", "Could you travel to the {t}?", "The {t} is where you should be."],
}
P_MO2G_PHRASINGS = {
    "canonical": ["First, go to the {r}. Then, go {d} to find the {t}."],
    "train": ["First, go to the {r}. Then, go {d} to find the {t}.",
              "Go to the {r} first, then head {d} to find the {t}.",
              "Start at the {r}. From there, go {d} to the {t}.",
              "Walk to the {r}, then go {d} until you find the {t}.",
              "Navigate to the {r}. The {t} is {d} of it.",
              "The {t} is {d} of the {r}. Go to the {r} first, then find it.",
              "Find the {r}, then move {d} to reach the {t}.",
              "Go to the {r} and then search {d} for the {t}."],
    "heldout": ["Make your way to the {r}, and afterwards travel {d} to locate the {t}.",
                "Begin by visiting the {r}; the {t} lies to the {d}.",
                "Head for the {r}. Next, move {d} and look for the {t}.",
                "I need you to reach the {r} and then explore {d} to find the {t}."],
}


def phrase(setting: str, phrasings: str, rng: np.random.Generator, target: str,
           reference: str | None = None, direction: str | None = None) -> str:
    table = MO1G_PHRASINGS if setting == "mo1g" else P_MO2G_PHRASINGS
    template = table[phrasings][int(rng.integers(len(table[phrasings])))]
    return template.format(t=target, r=reference, d=direction)


def _free_cells(blocked: np.ndarray) -> list[Cell]:
    rows, cols = np.nonzero(~blocked)
    return [(int(r), int(c)) for r, c in zip(rows, cols)]


def _pick(rng: np.random.Generator, cells: list[Cell]) -> Cell:
    return cells[int(rng.integers(len(cells)))]


def generate_episode(setting: str, rng: np.random.Generator, index: int, *,
                     size: tuple[int, int] = (16, 16), vocabulary: list[str] | None = None,
                     phrasings: str = "canonical", obstacles_first: bool = True,
                     view_radius: int = 6, max_steps: int = 64) -> Episode:
    """Draw one solvable episode. Retries internally until the target is reachable."""
    vocab = vocabulary or VOCABULARY
    h, w = size
    while True:
        blocked = np.zeros(size, dtype=bool)
        n_obstacles = int(rng.integers(3, 11))
        n_objects = int(rng.integers(5, 9))
        names = [str(n) for n in rng.choice(vocab, size=min(n_objects, len(vocab)), replace=False)]
        if obstacles_first:
            for cell in rng.choice(h * w, size=n_obstacles, replace=False):
                blocked[divmod(int(cell), w)] = True
        free = _free_cells(blocked)
        agent = _pick(rng, free)
        placed: dict[str, Cell] = {}
        taken = {agent}
        reference = None
        if setting == "mo1g":
            target = names[0]
            candidates = [c for c in free if c not in taken]
            placed[target] = _pick(rng, candidates)
        else:
            target, reference = names[0], names[1]
            far = [c for c in free if 6 < chebyshev(c, agent) <= 12]
            if not far:
                continue
            placed[target] = _pick(rng, far)
            near = [c for c in free if chebyshev(c, placed[target]) <= 6
                    and chebyshev(c, agent) <= view_radius and c != agent and c != placed[target]]
            if not near:
                continue
            placed[reference] = _pick(rng, near)
        taken |= set(placed.values())
        for name in names:
            if name not in placed:
                options = [c for c in free if c not in taken]
                placed[name] = _pick(rng, options)
                taken.add(placed[name])
        if not obstacles_first:
            # the authors' setting: route on the empty grid first, then obstacles off the route
            route = set(canonical_path(np.ones(size, bool), agent, placed[target]) or [])
            if reference:
                route |= set(canonical_path(np.ones(size, bool), agent, placed[reference]) or [])
                route |= set(canonical_path(np.ones(size, bool), placed[reference], placed[target]) or [])
            spare = [c for c in free if c not in taken and c not in route]
            for k in rng.choice(len(spare), size=min(n_obstacles, len(spare)), replace=False):
                blocked[spare[int(k)]] = True
        dist = bfs_distances(~blocked, agent)
        goals = [placed[target]] + ([placed[reference]] if reference else [])
        if any(dist[g] < 0 for g in goals):
            continue
        direction = compass_direction(placed[reference], placed[target]) if reference else None
        prefix = "mo1g" if setting == "mo1g" else "p-mo2g"
        rows, cols = np.nonzero(blocked)
        return Episode(
            format=FORMAT, id=f"{prefix}-{index:06d}", setting=setting, size=size, agent=agent,
            obstacles=[(int(r), int(c)) for r, c in zip(rows, cols)],
            objects=[ObjectSpec(name=n, cell=placed[n]) for n in names],
            instruction=phrase(setting, phrasings, rng, target, reference, direction),
            target=target, reference=reference,
            view_radius=view_radius if setting == "p-mo2g" else None, max_steps=max_steps,
        )


def generate_episodes(setting: str, n: int, seed: int, **kwargs) -> list[Episode]:
    rng = np.random.default_rng(seed)
    return [generate_episode(setting, rng, i + 1, **kwargs) for i in range(n)]
