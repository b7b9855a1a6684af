import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from film_pip.grid import bfs_distances, step_cell
from film_pip.psi import trace_grid4


@st.composite
def problems(draw):
    h = draw(st.integers(2, 12))
    w = draw(st.integers(2, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    passable = rng.random((h, w)) > draw(st.floats(0.0, 0.6))
    agent = (int(rng.integers(h)), int(rng.integers(w)))
    noise = draw(st.sampled_from(["uniform", "nan", "extreme", "flat"]))
    path = rng.random((h, w))
    goal = rng.random((h, w))
    if noise == "nan":
        path[rng.random((h, w)) < 0.3] = np.nan
        goal[rng.random((h, w)) < 0.3] = np.nan
    elif noise == "extreme":
        path = path * 40 - 20
        goal = goal * 40 - 20
    elif noise == "flat":
        path[:] = 0.0
        goal[:] = 0.0
    use_goal = draw(st.booleans())
    return passable, agent, path, goal if use_goal else None


@settings(max_examples=300, deadline=None)
@given(problems(), st.booleans())
def test_any_painting_gives_a_valid_route(problem, follow_paint):
    passable, agent, path, goal = problem
    res = trace_grid4(path, goal, passable, agent, follow_paint=follow_paint)
    assert res.waypoints[0] == agent
    cell = agent
    for action, nxt in zip(res.actions, res.waypoints[1:]):
        cell = step_cell(cell, action)
        assert cell == nxt
        assert 0 <= cell[0] < passable.shape[0] and 0 <= cell[1] < passable.shape[1]
        assert passable[cell], "psi stepped into an obstacle"
    assert len(res.actions) == len(res.waypoints) - 1
    reach = bfs_distances(passable | _at(passable.shape, agent), agent) >= 0
    assert reach[res.goal]


def _at(shape, cell):
    m = np.zeros(shape, bool)
    m[cell] = True
    return m


def test_clean_painted_path_is_followed_without_repair():
    passable = np.ones((5, 5), bool)
    passable[1:4, 2] = False
    path = np.zeros((5, 5))
    for c in [(2, 0), (1, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4)]:
        path[c] = 1.0
    goal = np.zeros((5, 5))
    goal[2, 4] = 1.0
    res = trace_grid4(path, goal, passable, (2, 0))
    assert res.waypoints[-1] == (2, 4) and res.repairs == 0 and not res.fallback
    assert len(res.actions) == 8


def test_broken_path_is_repaired_and_counted():
    passable = np.ones((4, 6), bool)
    path = np.zeros((4, 6))
    path[1, :2] = 1.0
    path[1, 4:] = 1.0  # a gap at columns 2-3
    goal = np.zeros((4, 6))
    goal[1, 5] = 1.0
    res = trace_grid4(path, goal, passable, (1, 0))
    assert res.waypoints[-1] == (1, 5) and res.repairs == 1 and not res.fallback


def test_path_painted_through_obstacle_never_enters_it():
    passable = np.ones((3, 5), bool)
    passable[1, 2] = False
    path = np.zeros((3, 5))
    path[1, :] = 1.0
    goal = np.zeros((3, 5))
    goal[1, 4] = 1.0
    res = trace_grid4(path, goal, passable, (1, 0))
    assert (1, 2) not in res.waypoints and res.waypoints[-1] == (1, 4) and res.repairs == 1


def test_unreachable_goal_falls_back():
    passable = np.ones((3, 5), bool)
    passable[:, 2] = False
    goal = np.zeros((3, 5))
    goal[1, 4] = 1.0
    res = trace_grid4(np.zeros((3, 5)), goal, passable, (1, 0))
    assert res.fallback and res.repairs == 1 and res.goal[1] < 2


def test_without_goal_channel_follows_paint_to_its_end():
    passable = np.ones((3, 6), bool)
    path = np.zeros((3, 6))
    path[0, :5] = 1.0
    res = trace_grid4(path, None, passable, (0, 0))
    assert res.waypoints[-1] == (0, 4)


def test_follow_paint_keeps_a_detour_that_touches_itself():
    # a U-turn into the waypoint at (1, 0) paints a 2 x 2 block: (0,1) (1,1) (1,0) ... then (2,1)
    passable = np.ones((4, 3), bool)
    path = np.zeros((4, 3))
    for c in [(0, 1), (1, 1), (1, 0), (2, 0), (2, 1), (3, 1)]:
        path[c] = 1.0
    goal = np.zeros((4, 3))
    goal[3, 1] = 1.0
    cheapest = trace_grid4(path, goal, passable, (0, 1))
    walked = trace_grid4(path, goal, passable, (0, 1), follow_paint=True)
    assert (1, 0) not in cheapest.waypoints  # the minimum-cost route cuts the corner
    assert walked.waypoints == [(0, 1), (1, 1), (1, 0), (2, 0), (2, 1), (3, 1)]
    assert walked.repairs == 0


def test_follow_paint_does_not_walk_back_over_the_trail():
    passable = np.ones((3, 3), bool)
    path = np.ones((3, 3))
    goal = np.zeros((3, 3))
    goal[2, 2] = 1.0
    trail = np.zeros((3, 3), bool)
    trail[0, 1] = True  # where the agent came from
    assert trace_grid4(path, goal, passable, (1, 1), follow_paint=True).waypoints[1] == (0, 1)
    res = trace_grid4(path, goal, passable, (1, 1), follow_paint=True, visited=trail)
    assert (0, 1) not in res.waypoints and res.waypoints[-1] == (2, 2)
