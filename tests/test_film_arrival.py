"""psi at a plan's end in the FILM slot: the last leg to the goal object, and the search."""

import numpy as np

from adapters.film.arrival import chosen_instance, fine_centre, frontier_leg, last_leg, standing_cells
from film_pip.types import Plan


def one_hot(shape, *cells):
    m = np.zeros(shape, bool)
    for c in cells:
        m[c] = True
    return m


def test_last_leg_leaves_the_diagonal_for_a_cell_that_sees_the_object_squarely():
    passable = np.ones((12, 12), bool)
    instance = one_hot((12, 12), (3, 3))
    passable[instance] = False
    agent = (7, 7)  # on the diagonal, 1.4 m away
    leg = last_leg(passable, agent, instance)
    assert leg, "the agent must move off the diagonal"
    end = leg[-1]
    assert standing_cells(instance, (3.0, 3.0), 1.25, 30.0)[end]
    angle = np.degrees(np.arctan2(3 - end[0], 3 - end[1]))
    assert abs((angle + 45) % 90 - 45) <= 30
    assert all(passable[c] for c in leg)


def test_last_leg_is_empty_where_the_agent_already_stands_well():
    passable = np.ones((12, 12), bool)
    instance = one_hot((12, 12), (3, 3))
    assert last_leg(passable, (3, 6), instance) == []


def test_last_leg_never_crosses_a_known_obstacle():
    passable = np.ones((12, 12), bool)
    passable[:, 5] = False  # a wall with one gap
    passable[10, 5] = True
    instance = one_hot((12, 12), (2, 1))
    leg = last_leg(passable, (2, 8), instance, reach_m=0.75)  # every standing cell is behind the wall
    assert leg and all(passable[c] for c in leg) and (10, 5) in leg


def test_chosen_instance_follows_the_plans_goal_channel_not_the_agent():
    goal = one_hot((12, 12), (1, 1), (10, 10))
    goal_map = np.zeros((12, 12), np.float32)
    goal_map[9, 9] = 1.0
    plan = Plan(path_map=np.zeros((12, 12)), goal_map=goal_map, waypoints=[(2, 2), (9, 9)], actions=[])
    assert chosen_instance(goal, plan, agent=(2, 2))[10, 10]
    assert chosen_instance(goal, None, agent=(2, 2))[1, 1]


def test_fine_centre_reads_the_side_of_the_cell_the_object_is_on():
    instance = one_hot((4, 4), (1, 2))
    fine = np.zeros((20, 20), bool)
    fine[5:8, 10:13] = True  # the top-left 3 x 3 of canvas cell (1, 2)
    r, c = fine_centre(fine, instance, 5)
    assert r < 1.0 and c < 2.0 and abs(r - 0.8) < 1e-6


def test_frontier_leg_walks_to_the_nearest_known_cell_next_to_unknown_space():
    observed = np.zeros((10, 10), bool)
    observed[:, :6] = True
    passable = np.ones((10, 10), bool)
    leg = frontier_leg(passable, observed, (5, 1))
    assert leg and leg[-1] == (5, 5)
    assert frontier_leg(passable, np.ones((10, 10), bool), (5, 1)) == []
