"""The data that crosses the planner slot: ``PlanRequest`` in, ``Plan`` out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from film_pip.grid import Cell, turns_to_face_up

# Labels every canvas uses besides object names.
FREE, OBSTACLE, AGENT, UNKNOWN = "free", "obstacle", "agent", "unknown"
SPECIAL_LABELS = (FREE, OBSTACLE, AGENT, UNKNOWN)
# Free cells the agent has occupied, where a world shows its trail (FILM's past-locations channel).
VISITED = "visited"


@dataclass
class PlanRequest:
    """What a world shows a planner at one moment.

    ``labels`` holds ids into ``label_names`` per cell: the semantic map, with unobserved cells
    labelled ``unknown``. ``passable`` marks the cells a move may enter as far as the agent knows
    (known obstacles and off-map are never passable; unobserved cells are, optimistically).
    """

    labels: np.ndarray
    label_names: list[str]
    passable: np.ndarray
    agent: Cell
    instruction: str
    observed: np.ndarray | None = None
    heading: int | None = None
    # the heading the agent had when the instruction was given: its "left" and "right" mean that frame
    instruction_heading: int | None = None
    goal_hints: dict[str, Any] = field(default_factory=dict)
    # a goal channel given to the planner, (H, W) in [0, 1]: PIP keeps it and inpaints the path around it
    known_goal: np.ndarray | None = None
    previous: "Plan | None" = None
    # Ground truth that only the oracle backend may read (true passable map, target cell).
    privileged: dict[str, Any] = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.labels.shape)  # type: ignore[return-value]

    def turns_to(self, canvas_frame: str) -> int:
        """The ``np.rot90`` quarter turns that bring this canvas into ``canvas_frame``: ``map`` (as it
        lies), ``agent`` (the agent faces up) or ``instruction`` (it faces up as when the instruction
        was given)."""
        if canvas_frame == "map":
            return 0
        attr = {"agent": "heading", "instruction": "instruction_heading"}[canvas_frame]
        heading = getattr(self, attr)
        if heading is None:
            raise ValueError(f"a canvas in the {canvas_frame!r} frame needs the PlanRequest's {attr}")
        return turns_to_face_up(heading)

    def label_grid(self) -> np.ndarray:
        """(H, W) array of label names."""
        return np.asarray(self.label_names, dtype=object)[self.labels]

    def cells_labelled(self, name: str) -> list[Cell]:
        if name not in self.label_names:
            return []
        rows, cols = np.nonzero(self.labels == self.label_names.index(name))
        return [(int(r), int(c)) for r, c in zip(rows, cols)]


@dataclass
class Plan:
    """A painted plan plus the route psi traced through it.

    ``path_map`` and ``goal_map`` are (H, W) in [0, 1]. ``waypoints`` starts at the agent's cell;
    ``actions`` are the world's action ids that follow it.
    """

    path_map: np.ndarray
    goal_map: np.ndarray | None
    waypoints: list[Cell]
    actions: list[int]
    denoiser_calls: int = 0
    seconds: float = 0.0
    repairs: int = 0
    fallback: bool = False
    raw: np.ndarray | None = None  # the model's output in its own scale, for warm starts
    # what a stateful planner carries from one plan of an episode to the next (the Decision
    # Transformer's history): the next request's ``previous`` is this plan
    memory: Any = None

    @property
    def goal_cell(self) -> Cell | None:
        return self.waypoints[-1] if self.waypoints else None
