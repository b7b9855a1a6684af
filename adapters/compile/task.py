"""One CompILE episode being played: the true grid, what the agent has seen, and its moves."""

from __future__ import annotations

import numpy as np

from adapters.compile.episodes import Episode
from film_pip.grid import Cell, canonical_path, compass_direction, in_grid, step_cell
from film_pip.types import AGENT, FREE, OBSTACLE, SPECIAL_LABELS, UNKNOWN, VISITED, PlanRequest


def canvas_specials(mark_visited: bool) -> list[str]:
    """The labels a CompILE canvas uses besides object names."""
    return list(SPECIAL_LABELS) + ([VISITED] if mark_visited else [])


class CompileTask:
    """The world's rules (docs/worlds.md).

    A move into an obstacle or off the grid is refused: the agent stays and a collision is
    counted, which fails the episode. Entering the target cell ends the episode at once.

    With ``mark_visited``, the free cells the agent has occupied show as ``visited``: without its
    trail a planner cannot tell, one cell from the reference, whether it has been there yet.
    """

    def __init__(self, episode: Episode, mark_visited: bool = False):
        self.episode = episode
        self.shape: tuple[int, int] = tuple(episode.size)  # type: ignore[assignment]
        self.obstacles = np.zeros(self.shape, dtype=bool)
        for cell in episode.obstacles:
            self.obstacles[tuple(cell)] = True
        self.objects: dict[Cell, str] = {tuple(o.cell): o.name for o in episode.objects}  # type: ignore[misc]
        self.target_cell: Cell = episode.object_cell(episode.target)
        self.reference_cell: Cell | None = (
            episode.object_cell(episode.reference) if episode.reference else None
        )
        self.mark_visited = mark_visited
        specials = canvas_specials(mark_visited)
        self.label_names = specials + [o.name for o in episode.objects if o.name not in specials]
        self.agent: Cell = tuple(episode.agent)  # type: ignore[assignment]
        self.trajectory: list[Cell] = [self.agent]
        self.steps = 0
        self.collisions = 0
        self.observed = np.zeros(self.shape, dtype=bool)
        if episode.view_radius is None:
            self.observed[:] = True
        else:
            self._reveal(self.agent)
        self.terminated = self.agent == self.target_cell
        self.truncated = False

    # -- observation -------------------------------------------------------------------------
    def _reveal(self, cell: Cell) -> np.ndarray:
        r = self.episode.view_radius or max(self.shape)
        window = np.zeros(self.shape, dtype=bool)
        window[max(0, cell[0] - r): cell[0] + r + 1, max(0, cell[1] - r): cell[1] + r + 1] = True
        new = window & ~self.observed
        self.observed |= window
        return new

    def labels(self) -> np.ndarray:
        """(H, W) ids into ``label_names``: what the agent knows, unobserved cells as unknown."""
        ids = {n: i for i, n in enumerate(self.label_names)}
        grid = np.full(self.shape, ids[FREE], dtype=np.int64)
        grid[self.obstacles] = ids[OBSTACLE]
        if self.mark_visited:
            for cell in self.trajectory:
                grid[cell] = ids[VISITED]
        for cell, name in self.objects.items():
            grid[cell] = ids[name]
        grid[self.agent] = ids[AGENT]
        grid[~self.observed] = ids[UNKNOWN]
        return grid

    def true_labels(self) -> np.ndarray:
        saved, self.observed = self.observed, np.ones(self.shape, dtype=bool)
        try:
            return self.labels()
        finally:
            self.observed = saved

    @property
    def target_seen(self) -> bool:
        return bool(self.observed[self.target_cell])

    def goal_hints(self) -> dict:
        hints = {"target": self.episode.target}
        if self.episode.reference:
            hints["reference"] = self.episode.reference
            hints["direction"] = compass_direction(self.reference_cell, self.target_cell)  # type: ignore[arg-type]
        if self.episode.view_radius is not None:
            hints["view_radius"] = self.episode.view_radius
        return hints

    def plan_request(self, previous=None) -> PlanRequest:
        return PlanRequest(
            labels=self.labels(), label_names=self.label_names,
            passable=~(self.obstacles & self.observed), agent=self.agent,
            instruction=self.episode.instruction, observed=self.observed.copy(),
            goal_hints=self.goal_hints(), previous=previous,
            privileged={"passable": ~self.obstacles, "target_cell": self.target_cell},
        )

    # -- dynamics ----------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.terminated or self.truncated

    @property
    def success(self) -> bool:
        return self.terminated and self.collisions == 0

    def is_known_blocked(self, cell: Cell) -> bool:
        return not in_grid(cell, self.shape) or bool(self.observed[cell] and self.obstacles[cell])

    def step(self, action: int) -> dict:
        """Apply one move; returns what it revealed that matters for replanning."""
        nxt = step_cell(self.agent, int(action))
        revealed = np.zeros(self.shape, dtype=bool)
        if not in_grid(nxt, self.shape) or self.obstacles[nxt]:
            self.collisions += 1
        else:
            self.agent = nxt
            if self.episode.view_radius is not None:
                revealed = self._reveal(nxt)
        self.steps += 1
        self.trajectory.append(self.agent)
        if self.agent == self.target_cell:
            self.terminated = True
        elif self.steps >= self.episode.max_steps:
            self.truncated = True
        return {
            "target_revealed": bool(revealed[self.target_cell]),
            "obstacles_revealed": revealed & self.obstacles,
        }

    # -- expert ------------------------------------------------------------------------------
    def expert_path(self, start: Cell | None = None, via_reference: bool = True) -> list[Cell] | None:
        """The shortest route over the true map from ``start`` (default: the episode's start),
        via the reference first in P-MO2G unless ``via_reference`` is off."""
        free = ~self.obstacles
        start = tuple(self.episode.agent) if start is None else start  # type: ignore[assignment]
        if self.reference_cell is None or not via_reference:
            return canonical_path(free, start, self.target_cell)  # type: ignore[arg-type]
        first = canonical_path(free, start, self.reference_cell)  # type: ignore[arg-type]
        second = canonical_path(free, self.reference_cell, self.target_cell)
        if first is None or second is None:
            return None
        return first + second[1:]
