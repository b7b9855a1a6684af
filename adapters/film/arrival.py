"""What psi does in the FILM slot where a plan ends: the last leg to the goal object, or a search.

Last leg. A painted plan ends near where the model thinks the agent should stand. Once the goal object is on
the map, psi takes the instance the plan went for (the one nearest the goal channel's peak) and walks,
on cells not known to be obstacles, to the nearest pose whose stop reaches it: within ``reach_m``,
facing it. Where the channel also puts weight on other instances, it prefers a pose that reaches
them as well (between two instances a metre apart, one that reaches both; ``hedge_reach_m`` lets
those count out to the success radius): the model's second choice is then covered at no risk to its
first. The agent turns in 90 degree steps, so an object on the diagonal
(45 degrees off every heading) is a coin toss for the +-45 degree rule; views closer to straight on
are worth more.

A plan made once the object is on the map is not walked at all by default
(``ArrivalConfig.direct_when_found``): its goal channel picks the instance, and psi walks the
shortest way to the pose. The painted route adds nothing once the object is mapped, and it wanders: walking it
first took 1.6 times the expert's steps (median) on the valid_unseen episodes it solved.

With several instances of the goal type on the map, a ranker learnt on ALFRED's train split may choose the
first instead (``ArrivalConfig.instance_ranker``, ``adapters/film/instance_ranker.py``); PIP's own choices
then stay as the hedged others.

A plan that ends without the object in sight is a search: ``adapters/film/search.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy import ndimage

from film_pip.config import StrictModel
from film_pip.grid import Cell, bfs_distances, canonical_path
from film_pip.types import Plan

CELL_M = 0.25
EIGHT_CONNECTED = np.ones((3, 3), bool)


class ArrivalConfig(StrictModel):
    """What the FILM slot does with a plan made once the goal object is on the map (grid backends)."""

    direct_when_found: bool = Field(
        True, description="walk the shortest way to the pose that reaches the instance the plan's goal channel "
                          "chose, without first walking the painted route (false: the route first, then the "
                          "last leg)")
    max_last_legs: int = Field(
        8, ge=0, description="walks from a plan's end towards a pose that reaches the seen goal object; a walk cut "
                             "short by an obstacle the map had not shown counts as one")
    look_before_stop: int = Field(
        0, ge=0, description="at a plan's end with the goal object seen, before the last leg or the stop, turn "
                             "towards a heading whose view would still show at least this many unknown 25 cm "
                             "cells (search.view_gains), then plan again, so that an instance of the category "
                             "the camera has not yet shown can win (0: off)")
    max_stop_looks: int = Field(3, ge=0, description="quarter turns of those looks per episode")
    reach_m: float = Field(1.25, gt=0, description="the last leg ends within this distance of the instance the "
                                                    "plan chose, facing it (the success radius, 1.5 m, less a margin)")
    hedge_reach_m: float | None = Field(
        None, gt=0, description="the distance within which a stop counts as also reaching the plan's other "
                                "likely instances (null: reach_m); those are reached besides the chosen one, "
                                "never instead, so up to the success radius costs it nothing")
    ground_instances: bool = Field(
        False, description="with several instances of the goal type on the map, give PIP's goal channel the ones "
                           "that have the most types the step's words name within ground_radius_cells "
                           "(adapters/film/instance_grounding.py), so that PIP inpaints its path to them")
    ground_radius_cells: int = Field(4, ge=0, description="25 cm cells: how near a named type must be")
    instance_ranker: str | None = Field(
        None, description="with several instances of the goal type on the map, the instance ranker that may choose "
                          "the one the last leg goes for (adapters/film/instance_ranker.py): builtin:NAME or a "
                          "folder; null: PIP's goal channel alone chooses")
    ranker_confidence: float = Field(
        0.7, ge=0, le=1, description="the ranker's top probability from which its instance goes first; PIP's "
                                     "choices stay as the hedged others")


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


@dataclass
class Instance:
    """One connected part of the goal-object mask on the canvas, where its centre is, and how much
    the plan's goal channel puts on it, relative to its peak."""

    mask: np.ndarray
    centre: tuple[float, float]
    weight: float


def weighted_instances(goal: np.ndarray, goal_fine: np.ndarray, plan: Plan | None, agent: Cell, pool: int,
                       min_weight: float = 0.1) -> list[Instance]:
    """The goal object's instances that the plan may have gone for, the one it went for first
    (``chosen_instance``, weight 1). With a goal channel, each other instance weighs the channel's
    peak on and around it, relative to the channel's peak; those under ``min_weight`` are dropped."""
    chosen = chosen_instance(goal, plan, agent)
    instances = [Instance(chosen, fine_centre(goal_fine, chosen, pool), 1.0)]
    goal_map = plan.goal_map if plan is not None else None
    if goal_map is None or float(goal_map.max()) <= 0.0:
        return instances
    parts, count = ndimage.label(goal & ~chosen, structure=EIGHT_CONNECTED)
    for k in range(1, count + 1):
        mask = parts == k
        weight = float(goal_map[ndimage.binary_dilation(mask, EIGHT_CONNECTED)].max() / goal_map.max())
        if weight >= min_weight:
            instances.append(Instance(mask, fine_centre(goal_fine, mask, pool), min(weight, 0.99)))
    return instances


HEADINGS = (0, 90, 180, 270)  # FILM's o: 0 faces +column, 90 faces +row
VIEW_QUALITY = ((30.0, 1.0), (40.0, 0.9), (45.0, 0.5))  # off-axis limit, worth of such a view
MUST_REACH = 10.0  # more than all the other instances' worth: they are reached besides the first, never instead


def view_scores(instances: list[Instance], shape: tuple[int, int], reach_m: float,
                hedge_reach_m: float | None = None) -> np.ndarray:
    """(4, H, W): for each heading and standing cell, the weight of the instances that a stop there
    would count as reaching (within ``reach_m`` of the first, ``hedge_reach_m`` of the others,
    within 45 degrees of the heading), with views closer to straight on worth more. A pose that
    does not reach the first instance (the one the plan went for) scores below every pose that does."""
    rr, cc = np.indices(shape)
    scores = np.zeros((len(HEADINGS),) + tuple(shape))
    for i, inst in enumerate(instances):
        radius = reach_m if i == 0 or hedge_reach_m is None else hedge_reach_m
        near = (np.hypot(rr - inst.centre[0], cc - inst.centre[1]) * CELL_M <= radius) & ~inst.mask
        angle = np.degrees(np.arctan2(inst.centre[0] - rr, inst.centre[1] - cc))
        for k, heading in enumerate(HEADINGS):
            off = np.abs((angle - heading + 180.0) % 360.0 - 180.0)
            worth = np.zeros(shape)
            for limit, value in reversed(VIEW_QUALITY):
                worth[off <= limit] = value
            scores[k] += inst.weight * worth * near
            if i == 0:  # the instance the plan went for
                scores[k] += MUST_REACH * ((worth > 0) & near)
    return scores


def quarter_turns(heading: float, target: int) -> int:
    """Quarter turns from ``heading`` to ``target`` the short way round (0, 1 or 2)."""
    k = int(round((target - heading) / 90.0)) % 4
    return min(k, 4 - k)


def stand_for(passable: np.ndarray, agent: Cell, instances: list[Instance], heading: float,
              reach_m: float = 1.25, hedge_reach_m: float | None = None) -> tuple[list[Cell], int] | None:
    """Where to stop and which way to face: of the reachable poses that reach the first of
    ``instances``, the one that also reaches the most weight of the others (between two likely
    instances, one that reaches both); the nearest such pose, with the fewest turns. Returns the
    waypoints there (without the agent's cell; [] when the agent stands on it) and the heading;
    None when no reachable cell sees any instance."""
    grid = passable.copy()
    grid[agent] = True
    dist = bfs_distances(grid, agent)
    scores = view_scores(instances, passable.shape, reach_m, hedge_reach_m)
    scores[:, dist < 0] = 0.0
    best = float(scores.max())
    if best <= 0.0:
        return None
    ks, rows, cols = np.nonzero(scores >= best - 1e-6)
    order = min(range(len(ks)), key=lambda i: (dist[rows[i], cols[i]], quarter_turns(heading, HEADINGS[ks[i]])))
    cell = (int(rows[order]), int(cols[order]))
    path = canonical_path(grid, agent, cell) if cell != agent else [agent]
    return list(path[1:]), HEADINGS[ks[order]]
