"""psi at a plan's end in the FILM slot: the last leg to the goal object."""

import numpy as np

from adapters.film.arrival import Instance, chosen_instance, fine_centre, stand_for, weighted_instances
from adapters.film.conventions import ROTATE_LEFT, ROTATE_RIGHT, STOP, face_heading
from film_pip.types import Plan


def one_hot(shape, *cells):
    m = np.zeros(shape, bool)
    for c in cells:
        m[c] = True
    return m


def reaches(end, facing, centre, radius_m=1.25):
    """A stop at ``end`` facing ``facing`` counts as reaching ``centre``: within the radius, within 45 degrees."""
    angle = np.degrees(np.arctan2(centre[0] - end[0], centre[1] - end[1]))
    return (np.hypot(end[0] - centre[0], end[1] - centre[1]) * 0.25 <= radius_m
            and abs((angle - facing + 180) % 360 - 180) <= 45)


def single(instance, weight=1.0):
    rows, cols = np.nonzero(instance)
    return Instance(instance, (float(rows.mean()), float(cols.mean())), weight)


def test_last_leg_leaves_the_diagonal_for_a_cell_that_sees_the_object_squarely():
    passable = np.ones((12, 12), bool)
    instance = one_hot((12, 12), (3, 3))
    passable[instance] = False
    agent = (7, 7)  # on the diagonal, 1.4 m away
    leg, facing = stand_for(passable, agent, [single(instance)], heading=0.0)
    assert leg, "the agent must move off the diagonal"
    end = leg[-1]
    assert np.hypot(end[0] - 3, end[1] - 3) * 0.25 <= 1.25
    angle = np.degrees(np.arctan2(3 - end[0], 3 - end[1]))
    assert abs((angle - facing + 180) % 360 - 180) <= 30
    assert all(passable[c] for c in leg)


def test_last_leg_is_empty_where_the_agent_already_stands_well_and_faces_the_object():
    passable = np.ones((12, 12), bool)
    instance = one_hot((12, 12), (3, 3))
    leg, facing = stand_for(passable, (3, 6), [single(instance)], heading=90.0)
    assert leg == [] and facing == 180  # the object is at -column: o = 180
    assert face_heading(90.0, facing) == ROTATE_LEFT and face_heading(180.0, facing) == STOP
    assert face_heading(270.0, facing) == ROTATE_RIGHT


def test_last_leg_never_crosses_a_known_obstacle():
    passable = np.ones((12, 12), bool)
    passable[:, 5] = False  # a wall with one gap
    passable[10, 5] = True
    instance = one_hot((12, 12), (2, 1))
    leg, _ = stand_for(passable, (2, 8), [single(instance)], heading=0.0, reach_m=0.75)  # all behind the wall
    assert leg and all(passable[c] for c in leg) and (10, 5) in leg


def test_a_stop_between_two_likely_instances_reaches_both():
    passable = np.ones((16, 16), bool)
    a, b = one_hot((16, 16), (4, 4)), one_hot((16, 16), (4, 8))  # a metre apart
    passable[a | b] = False
    agent = (12, 4)
    alone, _ = stand_for(passable, agent, [single(a)], heading=270.0)
    both, facing = stand_for(passable, agent, [single(a), single(b, 0.6)], heading=270.0)
    assert reaches(both[-1], facing, (4, 4)) and reaches(both[-1], facing, (4, 8))
    assert len(alone) < len(both)  # hedging costs steps, so it is not done for one instance


def test_hedge_reach_covers_a_second_instance_out_to_the_success_radius():
    passable = np.ones((20, 20), bool)
    a, b = one_hot((20, 20), (4, 4)), one_hot((20, 20), (4, 11))  # 1.75 m apart: no stop within 1.25 m of both
    passable[a | b] = False
    instances, agent = [single(a), single(b, 0.6)], (14, 4)
    leg, facing = stand_for(passable, agent, instances, heading=270.0)
    assert reaches(leg[-1], facing, (4, 4), 1.25) and not reaches(leg[-1], facing, (4, 11), 1.5)
    leg, facing = stand_for(passable, agent, instances, heading=270.0, hedge_reach_m=1.5)
    assert reaches(leg[-1], facing, (4, 4), 1.25) and reaches(leg[-1], facing, (4, 11), 1.5)


def test_weighted_instances_put_the_chosen_one_first_and_keep_those_with_goal_weight():
    goal = one_hot((12, 12), (1, 1), (1, 5), (10, 10))
    goal_map = np.zeros((12, 12), np.float32)
    goal_map[1, 2], goal_map[2, 5], goal_map[10, 10] = 0.9, 0.5, 0.05
    plan = Plan(path_map=np.zeros((12, 12)), goal_map=goal_map, waypoints=[(5, 5)], actions=[])
    fine = np.kron(goal, np.ones((5, 5), bool))
    got = weighted_instances(goal, fine, plan, (5, 5), 5)
    assert [round(i.weight, 2) for i in got] == [1.0, 0.56]
    assert got[0].mask[1, 1] and got[1].mask[1, 5]
    assert [i.weight for i in weighted_instances(goal, fine, None, (9, 9), 5)] == [1.0]


def test_a_second_choice_is_reached_besides_the_first_never_instead():
    passable = np.ones((16, 16), bool)
    a, b, c = one_hot((16, 16), (4, 4)), one_hot((16, 16), (12, 12)), one_hot((16, 16), (12, 8))
    passable[a | b | c] = False
    leg, facing = stand_for(passable, (8, 8), [single(a), single(b, 0.9), single(c, 0.9)], heading=0.0)
    assert reaches(leg[-1] if leg else (8, 8), facing, (4, 4))  # b and c together outweigh a, but a comes first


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
