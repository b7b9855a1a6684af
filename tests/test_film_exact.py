"""``film_exact`` is FILM's own planner, action for action: the 40 scenarios of ``tests/data/film_reference``
were recorded from FILM's code (``_plan``, ``_get_stg``, ``FMMPlanner``), and every action must match. These
are kept apart from ``tests/data/film_replay``, whose goldens the project's own ``film_fmm`` made."""

from pathlib import Path

import numpy as np
import pytest

from adapters.film.film_exact import FILMExact, FILMExactConfig, cross_dilation, fmm_to_goal
from adapters.film.planner import FILMPlanner
from adapters.film.reference import FILMStyleReplay, read_scenarios, replay

SCENARIOS = read_scenarios(Path(__file__).parent / "data" / "film_reference" / "film_fmm_sample.jsonl")


def test_the_reference_covers_what_film_does():
    actions = {a for s in SCENARIOS for a in s["film_actions"]}
    assert len(SCENARIOS) == 40 and actions == {0, 1, 2, 3, 5}
    assert {s["found_goal"] for s in SCENARIOS} == {0, 1}


@pytest.mark.parametrize("record", SCENARIOS, ids=lambda s: f"seed{s['seed']}")
def test_film_exact_chooses_films_action_at_every_step(record):
    result = replay(FILMExact(), record)
    t = result.first_difference
    assert t is None, (f"scenario {record['seed']}: step {t} of {len(result.actions)}: film_exact "
                       f"{result.actions[t]}, FILM {result.film_actions[t]} at pose {record['film_poses_xyo'][t]}")


def test_the_replay_fails_a_planner_that_is_not_films():
    """Cases that must fail: the improved FILM-style planner (it differs in 6 of the first 20 scenarios), and
    FILM's planner with another stop distance or obstacle dilation."""
    first = SCENARIOS[:20]
    assert sum(replay(FILMStyleReplay(), s).first_difference is not None for s in first) >= 3
    for config in (FILMExactConfig(stop_cond=0.70), FILMExactConfig(obstacle_selem=3)):
        assert any(replay(FILMExact(config), s).first_difference is not None for s in first), config


def test_film_exact_is_a_planner_of_the_slot():
    slot = FILMPlanner.from_config({"type": "film_exact"})
    assert isinstance(slot.backend, FILMExact) and slot.film_native
    obstacles = np.zeros((240, 240), np.float32)
    obstacles[:3], obstacles[-3:], obstacles[:, :3], obstacles[:, -3:] = 1, 1, 1, 1
    goal = np.zeros_like(obstacles)
    goal[120, 200] = 1
    inputs = {"map_pred": obstacles, "exp_pred": np.ones_like(obstacles), "goal": goal, "found_goal": 1,
              "pose_pred": np.array([6.0, 6.0, 0.0, 0, 240, 0, 240])}
    assert slot.plan(inputs) == 1  # the goal lies straight ahead (o = 0 faces +column)
    inputs["pose_pred"] = np.array([9.9, 6.0, 0.0, 0, 240, 0, 240])  # 2 cells short of it: FILM stops
    assert slot.plan(inputs) == 0


def test_unseen_goal_is_films_one_exploration_cell():
    """Without the goal object on the map, FILM's main loop plans to one cell drawn once from numpy seeded
    by the process index; a stop there is not at the real goal, so FILM looks around (5), then turns left."""
    planner = FILMExact()
    np.random.seed(0)
    r = np.random.choice(240)
    np.random.seed(1000)
    c = np.random.choice(240)
    obstacles = np.zeros((240, 240), np.float32)
    empty = np.zeros_like(obstacles)
    pose = np.array([c * 0.05, r * 0.05, 0.0, 0, 240, 0, 240])
    inputs = {"map_pred": obstacles, "exp_pred": np.ones_like(obstacles), "goal": empty, "found_goal": 0,
              "pose_pred": pose}
    actions = [planner.act(dict(inputs))[0] for _ in range(5)]
    assert actions == [5, 5, 5, 5, 2]


def test_cross_dilation_and_fmm_as_film_computes_them():
    goal = np.zeros((242, 242))
    goal[0, 5] = 1
    grown = cross_dilation(goal.copy(), 2)
    assert grown[0, 3:8].all() and grown[2, 5] == 1 and grown[0, 0] == 0  # kept inside the map
    trav = np.ones((10, 10))
    trav[:, 4] = 0
    g = np.zeros((10, 10))
    g[0, 0] = 1
    dist = fmm_to_goal(trav, g)
    assert dist[0, 0] == 0 and dist[9, 3] > dist[0, 3] > 0
    assert dist[0, 9] == dist.max()  # behind the wall: unreachable, the largest distance


def _films_cross(goal, magnitude, thickness=3):
    """FILM's ``_add_cross_dilation`` as FILM writes it: line by line from each goal cell."""
    out = goal.copy()
    for i, j in zip(*np.where(goal != 0)):
        rows = list(range(i - magnitude, i + magnitude + 1)) + [i] * (2 * magnitude + 1)
        cols = [j] * (2 * magnitude + 1) + list(range(j - magnitude, j + magnitude + 1))
        for th in range(thickness):
            for k in (i + th, i - th):
                rows += list(range(i - magnitude, i + magnitude + 1)) + [k] * (2 * magnitude + 1)
            for k in (j + th, j - th):
                cols += [k] * (2 * magnitude + 1) + list(range(j - magnitude, j + magnitude + 1))
        for a, b in zip(rows, cols):
            if 0 <= a <= 241 and 0 <= b <= 241:
                out[a, b] = 1
    return out


def test_the_cross_is_films_line_by_line_cross():
    rng = np.random.default_rng(5)
    for _ in range(15):
        goal = np.zeros((242, 242))
        for _ in range(int(rng.integers(1, 5))):
            r, c = rng.integers(0, 242, size=2)
            goal[r: r + 2, c: c + 3] = 1
        magnitude = int(rng.integers(0, 61))
        assert np.array_equal(cross_dilation(goal.copy(), magnitude), _films_cross(goal, magnitude)), magnitude
