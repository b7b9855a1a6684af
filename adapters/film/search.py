"""What psi does in the FILM slot while the goal object is not yet on the map: where to look, where to walk.

A plan that ends without the object in sight went where the model believed it to be. psi then looks
around, but only towards headings whose view would still show unknown space (a quarter turn costs a
step, and FILM's camera already saw what lies ahead), asks for a new plan from the map it revealed,
and, when that plan stays put, walks to the nearest frontier (a known free cell beside unknown
space) and looks again, until the object is seen or no frontier is left.

``SearchConfig.strategy`` chooses who leads while the object is unseen: ``belief`` (the backend's plan,
which for PIP goes where its goal channel believes the object to be) or ``frontier`` (the backend is not
asked until the object is seen; the agent looks around and walks from frontier to frontier), the
fallback that belief search is measured against on the same episodes.
"""

from __future__ import annotations

import numpy as np
from functools import lru_cache
from typing import Literal

from pydantic import Field, field_validator
from scipy import ndimage

from adapters.film.arrival import HEADINGS, quarter_turns, walk_to_nearest
from adapters.film.room_prior import RoomPrior
from film_pip.config import StrictModel
from film_pip.grid import Cell, line_cells


class SearchConfig(StrictModel):
    """The FILM slot's search for a goal object not yet on the map (grid backends: pip, fmm, oracle)."""

    strategy: Literal["belief", "frontier"] = Field(
        "belief", description="while the goal object is unseen: follow the backend's plan (belief: PIP's goal "
                              "channel paints where the object is likely to be) or walk to frontiers without "
                              "asking the backend (frontier)")
    room_prior: str | None = Field(
        None, description="belief search: a room prior (builtin:alfred-train, or a JSON file of "
                          "adapters/alfred/priors.py) whose likeliest unseen cell PIP's goal channel is given while "
                          "the object is unseen; PIP inpaints the path to it (adapters/film/room_prior.py)")
    prior_sigma: float = Field(2.0, gt=0, description="width in cells of the blob the room prior paints")
    look_min_gain: int = Field(
        6, ge=0, description="a look-around turns only towards a heading whose view would show at least this "
                             "many unknown 25 cm cells (0: three quarter turns every time)")
    max_look_arounds: int = Field(8, ge=0, description="look-arounds at a plan's end that ask for a new plan")
    until_found: bool = Field(
        True, description="after max_look_arounds, keep walking to frontiers until the object is seen or none is "
                          "left (false: stop there)")


    @field_validator("room_prior")
    @classmethod
    def _prior_readable(cls, spec: str | None) -> str | None:
        if spec is not None:
            load_prior(spec)
        return spec


@lru_cache(maxsize=8)
def load_prior(spec: str) -> RoomPrior:
    """A room prior, read once per process (every episode builds its own slot)."""
    return RoomPrior.load(spec)


LINE_SAMPLES = 12  # points along each line of sight tested against known obstacles


def view_gains(observed: np.ndarray, passable: np.ndarray, agent: Cell, headings, fov_degrees: float = 60.0,
               near_cells: float = 2.0, far_cells: float = 16.0) -> dict[int, int]:
    """For each of ``headings`` (FILM's o: 0 faces +column, 90 faces +row), the unknown cells that a
    look along it could show: inside the view's wedge and range, with no known obstacle on the line
    to them. The geometry is computed once for all headings."""
    rr, cc = np.indices(observed.shape)
    dr, dc = rr - agent[0], cc - agent[1]
    dist = np.hypot(dr, dc)
    angle = np.degrees(np.arctan2(dr, dc))
    candidates = (dist >= near_cells) & (dist <= far_cells) & ~observed
    known_obstacle = observed & ~passable
    gains = {}
    for heading in headings:
        off = np.abs((angle - heading + 180.0) % 360.0 - 180.0)
        rows, cols = np.nonzero(candidates & (off <= fov_degrees / 2.0))
        r, c, _ = line_cells(agent, rows, cols, LINE_SAMPLES + 2)
        gains[heading] = int((~known_obstacle[r[:, 1:-1], c[:, 1:-1]].any(1)).sum())
    return gains


def view_gain(observed: np.ndarray, passable: np.ndarray, agent: Cell, heading: float, **view) -> int:
    """``view_gains`` for one heading."""
    return view_gains(observed, passable, agent, [heading], **view)[heading]


def best_look(observed: np.ndarray, passable: np.ndarray, agent: Cell, heading: float,
              min_gain: int) -> int | None:
    """The heading, other than the current one, whose look shows the most unknown cells (ties: the
    fewer turns); None when no heading shows ``min_gain`` cells."""
    current = int(round(heading / 90.0)) % 4 * 90
    gains = view_gains(observed, passable, agent, [h for h in HEADINGS if h != current])
    best = max(gains, key=lambda h: (gains[h], -quarter_turns(heading, h)))
    return best if gains[best] >= min_gain else None


def frontier_leg(passable: np.ndarray, observed: np.ndarray, agent: Cell, min_steps: int = 2) -> list[Cell]:
    """Waypoints to the nearest frontier cell at least ``min_steps`` away: a known, passable cell
    with an unknown 4-neighbour. Empty when there is none."""
    near_unknown = ndimage.binary_dilation(~observed, structure=ndimage.generate_binary_structure(2, 1))
    frontier = observed & passable & near_unknown
    rr, cc = np.indices(observed.shape)
    frontier &= np.abs(rr - agent[0]) + np.abs(cc - agent[1]) >= min_steps
    return walk_to_nearest(passable, agent, frontier) or []
