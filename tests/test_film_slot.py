"""FILM's conventions and the FILM planner slot, on hand-made ``planner_inputs``."""

import numpy as np
import pytest

from adapters.film.conventions import MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT, STOP, pose_to_cell, turn_or_go
from adapters.film.fmm_backend import FILMFMM, FILMFMMConfig
from adapters.film.planner import FILMPlanner, canvas_request, pool_max
from adapters.film.search import SearchConfig


def inputs(cell=(120, 120), o=0.0, goal_cell=None, obstacles=(), size=240):
    """planner_inputs with the agent at ``cell`` (row, col) facing FILM heading ``o``."""
    map_pred = np.zeros((size, size), np.float32)
    for r0, r1, c0, c1 in obstacles:
        map_pred[r0:r1, c0:c1] = 1.0
    goal = np.zeros((size, size), np.float32)
    if goal_cell is not None:
        goal[goal_cell] = 1.0
    # FILM: row = y*100/5 - gx1, col = x*100/5 - gy1
    pose = np.array([(cell[1] + 0.5) * 0.05, (cell[0] + 0.5) * 0.05, o, 0, size, 0, size], np.float32)
    return {"map_pred": map_pred, "exp_pred": np.ones((size, size), np.float32), "pose_pred": pose,
            "goal": goal, "found_goal": int(goal_cell is not None), "wait": False}


def known_goal_recorder():
    """An FMM backend that records the known goal channel of every request the slot sends it."""
    from film_pip.planners.fmm import FMMPlanner

    class KnownGoals(FMMPlanner):
        def plan(self, request):
            self.known.append(request.known_goal)
            return super().plan(request)

    backend = KnownGoals()
    backend.known = []
    return backend


def test_pose_to_cell_follows_film():
    cell, o = pose_to_cell([1.0, 2.0, 450.0, 10, 250, 5, 245])
    assert cell == (int(2.0 * 100 / 5 - 10), int(1.0 * 100 / 5 - 5)) and o == 90.0


@pytest.mark.parametrize("target, action", [
    ((120, 140), MOVE_AHEAD),    # straight ahead along +col
    ((140, 120), ROTATE_LEFT),   # +row is o = 90: turning left raises o
    ((100, 120), ROTATE_RIGHT),  # -row is o = -90
    ((130, 140), MOVE_AHEAD),    # within half a turn
])
def test_heading_to_action(target, action):
    assert turn_or_go(0.0, (120, 120), target) == action


def test_fmm_walks_to_the_goal_and_stops_facing_it():
    planner = FILMPlanner(FILMFMM(FILMFMMConfig()))
    planner.reset({})
    cell, o = (120, 120), 0.0
    goal = (120, 160)
    actions = []
    for _ in range(20):
        a = planner.plan(inputs(cell, o, goal))
        actions.append(a)
        if a == STOP:
            break
        if a == MOVE_AHEAD:
            cell = (cell[0], cell[1] + 5)
    assert actions[-1] == STOP and set(actions[:-1]) == {MOVE_AHEAD}
    assert np.hypot(goal[0] - cell[0], goal[1] - cell[1]) < 11  # FILM's stop rule


def test_fmm_goes_around_a_wall_and_never_stops_without_the_goal():
    planner = FILMPlanner(FILMFMM(FILMFMMConfig(exploration="frontier")))
    planner.reset({})
    wall = [(90, 150, 124, 127)]  # a wall right in front
    first = planner.plan(inputs((120, 120), 0.0, (120, 150), wall))
    assert first in (ROTATE_LEFT, ROTATE_RIGHT)  # the straight route is blocked
    explore = planner.plan(inputs((120, 120), 0.0, None))
    assert explore != STOP



def test_fmm_frontier_exploration_skips_a_frontier_walled_off_by_the_map():
    """A pocket of unknown space behind mapped walls is the nearest frontier, but no route leads there."""
    fmm = FILMFMM(FILMFMMConfig(exploration="frontier"))
    x = inputs((120, 120), 0.0, None, obstacles=[(95, 145, 135, 140), (95, 145, 170, 175), (95, 100, 135, 175),
                                                 (140, 145, 135, 175)])
    exp = np.zeros((240, 240), np.float32)
    exp[60:180, 60:200] = 1.0  # the known area ends 60 cells away
    exp[115:125, 150:160] = 0.0  # unknown inside the walled pocket, about 30 cells away
    x["exp_pred"] = exp
    fmm.act(x, (120, 120), 0.0)
    r, c = fmm.explore_goal
    assert not (95 <= r < 145 and 135 <= c < 175)  # not the pocket
    assert exp[r, c] == 1.0 and (r in (60, 179) or c in (60, 199))  # the known area's edge


def test_fmm_short_term_goal_never_lands_in_an_obstacle():
    fmm = FILMFMM(FILMFMMConfig())
    trav = np.ones((40, 40), bool)
    trav[15:25, 25:] = False  # ahead of the agent
    dist = np.full((40, 40), 10.0)
    dist[20, 25] = 0.0  # a grown goal cell inside the obstacle
    dist[15, 15] = 9.0  # the best traversible candidate
    assert fmm.short_term_goal(dist, (20, 20), trav) == (15, 15)


def test_fmm_turns_rather_than_walks_into_a_known_obstacle_on_the_45_degree_tie():
    # the goal is diagonal (+row, +col) and straight ahead (+col) is a wall: FILM's rule says "ahead"
    planner = FILMPlanner(FILMFMM(FILMFMMConfig()))
    planner.reset({})
    a = planner.plan(inputs((120, 120), 0.0, (160, 160), obstacles=[(100, 121, 126, 140)]))
    assert a == ROTATE_LEFT  # towards +row (o = 90)


def test_fmm_faces_the_goal_object_centre_before_stopping():
    planner = FILMPlanner(FILMFMM(FILMFMMConfig()))
    planner.reset({})
    inp = inputs((120, 120), 0.0)
    inp["goal"][121:136, 122:125] = 1.0  # nearest cell (121, 122) is 27 degrees off, the centre 69
    inp["found_goal"] = 1
    assert planner.plan(inp) == ROTATE_LEFT  # towards +row (o = 90), not Stop


def test_canvas_request_pools_film_maps_x5():
    inp = inputs((122, 57), 90.0, goal_cell=(10, 10), obstacles=[(0, 5, 0, 240)])
    inp["sem_map_pred"] = np.zeros((1, 240, 240), np.float32)
    inp["sem_map_pred"][0, 100:105, 100:105] = 1.0
    inp["exp_pred"][:, 200:] = 0.0
    req = canvas_request(inp, ["CounterTop"], "go to the counter")
    assert req.shape == (48, 48) and req.agent == (24, 11) and req.heading == 90
    grid = req.label_grid()
    assert grid[0, 5] == "obstacle" and grid[20, 20] == "counter top" and grid[10, 45] == "unknown"
    assert not req.passable[0, 5] and req.passable[req.agent]
    assert pool_max(np.eye(10), 5)[1, 1] == 1.0


def test_recorded_planner_inputs_replay_to_the_same_actions():
    """Regression: FILM planner_inputs recorded in the ALFRED world (tests/data/make_film_replays.py)."""
    from pathlib import Path

    from adapters.film.recording import load_recording

    files = sorted((Path(__file__).parent / "data" / "film_replay").glob("*.npz"))
    assert files
    for path in files:
        info, steps, actions = load_recording(path)
        planner = FILMPlanner(FILMFMM(FILMFMMConfig()))
        planner.reset(info)
        assert [planner.plan(s) for s in steps] == actions, path.name


def _sink_slot(search=None, backend=None):
    from film_pip.planners.fmm import FMMPlanner

    planner = FILMPlanner(backend or FMMPlanner(), search)
    planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
    inp = inputs((122, 122), 0.0)
    inp["sem_map_pred"] = np.zeros((1, 240, 240), np.float32)
    return planner, inp


def test_grid_backend_looks_around_for_an_unseen_goal_before_stopping():
    """A grid plan that ends without the goal object in sight turns to look for it, then stops
    (``look_min_gain=0``: every quarter turn)."""
    planner, inp = _sink_slot(SearchConfig(look_min_gain=0))
    actions = [planner.plan(inp) for _ in range(4)]
    assert actions[:3] == [ROTATE_LEFT] * 3
    assert STOP in actions or planner.plan(inp) == STOP


def test_look_around_turns_only_towards_unseen_space():
    planner, inp = _sink_slot()
    assert planner.plan(inp) == STOP  # the whole map is known: no turn can show anything new
    planner, inp = _sink_slot()
    inp["exp_pred"][150:, :] = 0.0  # unknown beyond +row (FILM o = 90, a left turn from o = 0)
    assert planner.plan(inp) == ROTATE_LEFT
    planner, inp = _sink_slot()
    inp["exp_pred"][:95, :] = 0.0  # unknown beyond -row (o = 270)
    assert planner.plan(inp) == ROTATE_RIGHT


def test_search_walks_to_a_frontier_after_its_look_arounds_unless_told_to_stop():
    from film_pip.planners.fmm import FMMPlanner
    from film_pip.types import Plan

    class StaysPut(FMMPlanner):  # a backend whose plans never leave the agent's cell
        def plan(self, request):
            return Plan(np.zeros(request.shape), None, [request.agent], [])

    for until_found, moves in ((True, True), (False, False)):
        planner, inp = _sink_slot(SearchConfig(max_look_arounds=0, until_found=until_found), StaysPut())
        inp["exp_pred"][:, 170:] = 0.0  # unknown ahead, 2.4 m away: beyond what a look shows as new
        actions = [planner.plan(inp) for _ in range(4)]
        assert (MOVE_AHEAD in actions) == moves and (STOP in actions) != moves


def test_slot_keeps_the_heading_the_instruction_was_given_in():
    """The canvas frame of canvas_frame: instruction is the first step's heading, whatever the agent
    faces later; reset starts a new one."""
    from film_pip.planners.fmm import FMMPlanner

    class Seen(FMMPlanner):
        def plan(self, request):
            self.requests.append(request)
            return super().plan(request)

    backend = Seen()
    planner = FILMPlanner(backend)
    for first in (0.0, 180.0):
        backend.requests = []
        planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
        inp = inputs((122, 122), first)
        inp["sem_map_pred"] = np.zeros((1, 240, 240), np.float32)
        for o in (first, first + 90.0, first + 180.0, first + 270.0):
            inp["pose_pred"][2] = o
            planner.plan(inp)
        assert backend.requests and {r.instruction_heading for r in backend.requests} == {int(first)}
        assert backend.requests[-1].heading != int(first)


def test_a_plan_made_with_the_goal_in_sight_goes_straight_to_it_unless_told_to_walk_the_paint():
    """A backend whose painted route wanders off the other way, while its goal channel marks the object
    ahead: ``direct_when_found`` walks to the object at once; off, the slot first walks the route."""
    from adapters.film.arrival import ArrivalConfig
    from film_pip.planners.fmm import FMMPlanner
    from film_pip.types import Plan

    class WandersOff(FMMPlanner):
        def plan(self, request):
            r, c = request.agent
            goal_map = np.zeros(request.shape)
            goal_map[r, c + 6] = 1.0
            return Plan(np.zeros(request.shape), goal_map, [(r, c - k) for k in range(4)], [])

    for direct, first in ((True, {MOVE_AHEAD}), (False, {ROTATE_LEFT, ROTATE_RIGHT})):  # off: turn round
        planner = FILMPlanner(WandersOff(), arrival=ArrivalConfig(direct_when_found=direct))
        planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
        inp = inputs((122, 122), 0.0, goal_cell=(122, 152))  # the object 1.5 m ahead (+col)
        inp["sem_map_pred"] = np.zeros((1, 240, 240), np.float32)
        inp["sem_map_pred"][0][122, 152] = 1.0
        assert planner.plan(inp) in first


def test_grid_backend_remembers_a_failed_move_as_an_obstacle():
    """FILM's collision map for the grid backends: a MoveAhead that left the agent where it was
    blocks the cell ahead, so the next step goes round it instead of pushing into it again."""
    from film_pip.planners.fmm import FMMPlanner

    planner = FILMPlanner(FMMPlanner())
    planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
    inp = inputs((122, 122), 0.0, goal_cell=(122, 172))  # the sink 2.5 m ahead, on an empty map
    inp["sem_map_pred"] = inp["goal"][None].copy()
    assert planner.plan(inp) == MOVE_AHEAD
    assert planner.plan(inp) != MOVE_AHEAD  # same pose: the move failed into something unmapped
    assert planner.blocked[24, 25] and planner.blocked.sum() == 1
    planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
    assert planner.blocked is None


def test_look_before_stop_turns_to_unseen_space_then_plans_again():
    """``look_before_stop``: at the seen goal object, the agent first looks towards unknown space
    (behind it here), plans again from what that showed, and only then turns back and stops; off,
    it stops at once."""
    from adapters.film.arrival import ArrivalConfig
    from film_pip.planners.fmm import FMMPlanner

    class Counted(FMMPlanner):
        def plan(self, request):
            self.calls += 1
            return super().plan(request)

    for look, expected_turns in ((0, 0), (6, 2)):
        backend = Counted()
        backend.calls = 0
        planner = FILMPlanner(backend, arrival=ArrivalConfig(look_before_stop=look))
        planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
        inp = inputs((122, 122), 0.0, goal_cell=(122, 137))  # the sink 0.75 m ahead (+col)
        inp["sem_map_pred"] = inp["goal"][None].copy()
        inp["exp_pred"][:, :90] = 0.0  # unknown behind the agent (-col, FILM o = 180)
        actions = []
        while STOP not in actions and len(actions) < 12:
            actions.append(planner.plan(inp))
            turn = {ROTATE_LEFT: 90.0, ROTATE_RIGHT: -90.0}.get(actions[-1], 0.0)
            inp["pose_pred"][2] = (inp["pose_pred"][2] + turn) % 360.0
            if inp["pose_pred"][2] == 180.0:
                inp["exp_pred"][:, :90] = 1.0  # the look showed what was behind: nothing new
            assert actions[-1] != MOVE_AHEAD
        assert actions[-1] == STOP and inp["pose_pred"][2] == 0.0  # facing the sink again
        turns = actions[:expected_turns]
        assert len(set(turns)) <= 1 and all(a in (ROTATE_LEFT, ROTATE_RIGHT) for a in turns)
        assert backend.calls == (1 if look == 0 else 2)
        assert len(actions) == (1 if look == 0 else 5)  # two turns out, two back, stop


def test_last_legs_are_bounded_by_the_arrival_config():
    """With the sink out of reach ahead, the slot walks a last leg towards it; with no last legs
    allowed (``max_last_legs=0``) it stops where it stands."""
    from adapters.film.arrival import ArrivalConfig
    from film_pip.planners.fmm import FMMPlanner

    for legs, first in ((8, MOVE_AHEAD), (0, STOP)):
        planner = FILMPlanner(FMMPlanner(), arrival=ArrivalConfig(max_last_legs=legs))
        planner.reset({"instruction": "go to the sink", "categories": ["Sink"], "goal_type": "Sink"})
        inp = inputs((122, 122), 0.0, goal_cell=(122, 172))  # 2.5 m ahead, beyond the 1.25 m reach
        inp["sem_map_pred"] = inp["goal"][None].copy()
        assert planner.plan(inp) == first


def test_frontier_strategy_leaves_the_backend_out_until_the_goal_is_seen():
    """``search.strategy: frontier``: while the goal object is unseen the backend is never asked; the agent
    looks where a turn shows unknown space and walks to a frontier. The first step with the goal in sight
    asks it. ``belief`` asks it at once."""
    from film_pip.planners.fmm import FMMPlanner

    class Counting(FMMPlanner):
        calls = 0

        def plan(self, request):
            Counting.calls += 1
            return super().plan(request)

    for strategy, asked_while_unseen in (("frontier", False), ("belief", True)):
        Counting.calls = 0
        planner, inp = _sink_slot(SearchConfig(strategy=strategy), Counting())
        inp["exp_pred"][:, 170:] = 0.0  # unknown beyond +column, 2.4 m ahead: only a walk reveals it
        actions = [planner.plan(inp) for _ in range(6)]
        assert (Counting.calls > 0) == asked_while_unseen, strategy
        assert MOVE_AHEAD in actions and STOP not in actions, strategy
    seen = dict(inp, goal=np.zeros((240, 240), np.float32), found_goal=1)
    seen["goal"][122, 160] = 1.0
    planner.plan(seen)
    assert Counting.calls > 0
