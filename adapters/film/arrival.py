"""What psi does in the FILM slot where a plan ends: the last leg to the goal object, or a search.

Last leg. A painted plan ends near where the model thinks the agent should stand. Once the goal object is on
the map, psi picks the instance of it that the plan went for and walks, on cells not known to be
obstacles, to the nearest cell that sees it squarely: within ``reach_m`` and at most
``max_off_axis_deg`` off one of the four headings. The agent turns in 90 degree steps, so an object
on the diagonal (45 degrees off every heading) is a coin toss for the +-45 degree rule; a cell that
sees it closer to straight on is not.

Search. A plan that ends without the object in sight went where the model believed it to be. After
looking around, the agent asks for a new plan from the map it revealed; if that plan stays put, psi
walks to the nearest frontier (a free cell next to unknown space) and looks again.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from film_pip.grid import Cell, bfs_distances, canonical_path
from film_pip.types import Plan

CELL_M = 0.25
EIGHT_CONNECTED = np.ones((3, 3), bool)


def chosen_instance(goal: np.ndarray, plan: Plan | None, agent: Cell) -> np.ndarray:
    """The connected part of the goal-object mask nearest to where the plan was going: the peak of
    its goal channel, else the end of its route, else the agent."""
    anchor = agent
    if plan is not None and plan.goal_map is not None and float(plan.goal_map.max()) > 0.3:
        anchor = tuple(int(v) for v in np.unravel_index(int(np.argmax(plan.goal_map)), plan.goal_map.shape))
    elif plan is not None and plan.goal_cell is not None:
        anchor = plan.goal_cell
    parts, _ = ndimage.label(goal, structure=EIGHT_CONNECTED)
    rows, cols = np.nonzero(parts)
    k = int(np.argmin(np.hypot(rows - anchor[0], cols - anchor[1])))
    return parts == parts[rows[k], cols[k]]


def fine_centre(goal_fine: np.ndarray, instance: np.ndarray, pool: int) -> tuple[float, float]:
    """The centre of an instance's pixels on the fine map (``pool`` fine cells per canvas cell), in
    canvas coordinates: a canvas cell's centre is its index."""
    rows, cols = np.nonzero(goal_fine & np.kron(instance, np.ones((pool, pool), bool)))
    if not len(rows):
        rows, cols = np.nonzero(instance)
        return float(rows.mean()), float(cols.mean())
    half = (pool - 1) / 2.0
    return (float(rows.mean()) - half) / pool, (float(cols.mean()) - half) / pool


def standing_cells(instance: np.ndarray, centre: tuple[float, float], reach_m: float,
                   max_off_axis_deg: float) -> np.ndarray:
    """Cells within ``reach_m`` of ``centre`` (canvas coordinates) that see it at most
    ``max_off_axis_deg`` off a heading, and are not the object itself."""
    shape = instance.shape
    rr, cc = np.indices(shape)
    near = np.hypot(rr - centre[0], cc - centre[1]) * CELL_M <= reach_m
    angle = np.degrees(np.arctan2(centre[0] - rr, centre[1] - cc))
    square = np.abs((angle + 45.0) % 90.0 - 45.0) <= max_off_axis_deg
    return near & square & ~instance


def walk_to_nearest(passable: np.ndarray, agent: Cell, targets: np.ndarray) -> list[Cell] | None:
    """Waypoints (without the agent's cell) of a shortest walk to the nearest reachable ``targets``
    cell; [] when the agent stands on one, None when none can be reached."""
    grid = passable.copy()
    grid[agent] = True
    dist = bfs_distances(grid, agent)
    reachable = targets & (dist >= 0)
    if not reachable.any():
        return None
    rows, cols = np.nonzero(reachable)
    best = int(np.argmin(dist[rows, cols]))
    path = canonical_path(grid, agent, (int(rows[best]), int(cols[best])))
    return list(path[1:]) if path else None


def last_leg(passable: np.ndarray, agent: Cell, instance: np.ndarray, centre: tuple[float, float] | None = None,
             reach_m: float = 1.25, max_off_axis_deg: float = 30.0) -> list[Cell]:
    """Waypoints (without the agent's cell) to the nearest good standing cell of ``instance``, whose
    centre is ``centre`` (default: the mean of its cells); empty when the agent already stands on
    one, or none can be reached. Failing a square view, any cell within reach will do."""
    if centre is None:
        rows, cols = np.nonzero(instance)
        centre = (float(rows.mean()), float(cols.mean()))
    for limit in (max_off_axis_deg, 45.0):
        leg = walk_to_nearest(passable, agent, standing_cells(instance, centre, reach_m, limit))
        if leg is not None:
            return leg
    return []


def frontier_leg(passable: np.ndarray, observed: np.ndarray, agent: Cell, min_steps: int = 2) -> list[Cell]:
    """Waypoints to the nearest frontier cell at least ``min_steps`` away: a known, passable cell
    with an unknown 4-neighbour. Empty when there is none."""
    near_unknown = ndimage.binary_dilation(~observed, structure=ndimage.generate_binary_structure(2, 1))
    frontier = observed & passable & near_unknown
    rr, cc = np.indices(observed.shape)
    frontier &= np.abs(rr - agent[0]) + np.abs(cc - agent[1]) >= min_steps
    return walk_to_nearest(passable, agent, frontier) or []
