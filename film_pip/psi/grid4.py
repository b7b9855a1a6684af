"""psi for 4-connected grids: follow the painted path from the agent's cell to the goal.

The route is the minimum-cost 4-connected path over the cells the agent may enter, where a cell
costs ``1 + detour_cost * (1 - path)``. On a clean painted path that is the painted path itself.
Where the painting is broken (a gap, a stray blob, a cell painted onto an obstacle), the route
bridges it over known free cells; each plan whose route leaves the painted cells counts as one
repair. A goal that cannot be reached falls back to the reachable cell the plan rates highest.
Obstacles and off-grid cells are never on a route: they are impassable to the search.

With ``follow_paint`` on, a painted path that joins the agent to the goal is walked cell by cell
instead: a minimum-cost route cuts across any place where the painting touches itself (a U-turn
to a waypoint paints a 2 x 2 block, and the cheapest route skips the waypoint). The walk takes
the painted neighbour with the fewest onward painted neighbours (Warnsdorff's rule), among those
from which the goal stays reachable over painted cells not yet walked. Cells the agent has already
occupied (``visited``) come last: a replan every step must not walk back and forth across a blob.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.graph import MCP

from film_pip.grid import Cell, neighbours, path_actions


@dataclass
class PsiResult:
    waypoints: list[Cell]
    actions: list[int]
    goal: Cell
    repairs: int
    fallback: bool


def _argmax_cell(score: np.ndarray, allowed: np.ndarray, near: Cell) -> Cell | None:
    if not allowed.any():
        return None
    masked = np.where(allowed, score, -np.inf)
    best = masked.max()
    rows, cols = np.nonzero(masked >= best - 1e-6)
    # ties: the candidate nearest the agent, so a flat map never sends it far for nothing
    k = int(np.argmin(np.abs(rows - near[0]) + np.abs(cols - near[1])))
    return int(rows[k]), int(cols[k])


def path_endpoint(path_map: np.ndarray, passable: np.ndarray, agent: Cell, threshold: float) -> Cell:
    """Without a goal channel: the painted cell connected to the agent farthest along the paint."""
    painted = (path_map >= threshold) & passable
    painted[agent] = True
    cost = np.where(painted, 1.0, np.inf)
    costs, _ = MCP(cost, fully_connected=False).find_costs([agent])
    reach = np.isfinite(costs)
    if reach.sum() <= 1:
        far = _argmax_cell(path_map, passable, agent)
        return far if far is not None else agent
    return _argmax_cell(np.where(reach, costs, -np.inf), reach, agent) or agent


def follow_painted(painted: np.ndarray, agent: Cell, goal: Cell,
                   visited: np.ndarray | None = None) -> list[Cell] | None:
    """Walk the painted cells from ``agent`` to ``goal`` in order, or None if they do not join."""
    free = painted.copy()
    free[goal] = True
    free[agent] = False
    route, cur = [agent], agent
    while cur != goal:
        steps = [n for _, n in neighbours(cur, free.shape) if free[n]]
        if goal in steps:
            route.append(goal)
            break
        parts, _ = ndimage.label(free)
        steps = [n for n in steps if parts[n] == parts[goal]]
        if not steps:
            return None
        cur = min(steps, key=lambda n: (visited is not None and bool(visited[n]),
                                        sum(free[m] for _, m in neighbours(n, free.shape))))
        free[cur] = False
        route.append(cur)
    return route


def trace_grid4(path_map: np.ndarray, goal_map: np.ndarray | None, passable: np.ndarray,
                agent: Cell, *, threshold: float = 0.5, detour_cost: float = 4.0,
                follow_paint: bool = False, visited: np.ndarray | None = None) -> PsiResult:
    """Turn a painted plan into moves. Maps are (H, W) in [0, 1]; ``passable`` is bool (H, W)."""
    passable = np.asarray(passable, dtype=bool).copy()
    passable[agent] = True
    p = np.clip(np.nan_to_num(np.asarray(path_map, dtype=np.float64), nan=0.0), 0.0, 1.0)
    cost = np.where(passable, 1.0 + detour_cost * (1.0 - p), np.inf)
    mcp = MCP(cost, fully_connected=False)
    costs, _ = mcp.find_costs([agent])
    reachable = np.isfinite(costs)

    if goal_map is not None:
        g = np.nan_to_num(np.asarray(goal_map, dtype=np.float64), nan=0.0)
        goal = _argmax_cell(g, passable, agent)
    else:
        g = p
        goal = path_endpoint(p, passable, agent, threshold)
    fallback = goal is None or not reachable[goal]
    if fallback:
        goal = _argmax_cell(g, reachable, agent) or agent

    walked = None
    if follow_paint and goal != agent and not fallback:
        walked = follow_painted((p >= threshold) & passable, agent, goal, visited)
    if walked is not None:
        waypoints = walked
    else:
        waypoints = [agent] if goal == agent else [tuple(map(int, c)) for c in mcp.traceback(goal)]
    off_paint = any(p[c] < threshold for c in waypoints[1:])
    return PsiResult(
        waypoints=waypoints,
        actions=path_actions(waypoints),
        goal=goal,
        repairs=int(off_paint or fallback),
        fallback=fallback,
    )
