"""psi's search in the FILM slot while the goal object is unseen: where to look, which frontier."""

import numpy as np

from adapters.film.search import best_look, frontier_leg, view_gain


def room(size=20):
    observed = np.zeros((size, size), bool)
    passable = np.ones((size, size), bool)
    return observed, passable


def test_view_gain_counts_unknown_cells_in_the_wedge_the_heading_faces():
    observed, passable = room()
    observed[:, :10] = True  # everything left of column 10 is known; the agent faces +column at 0
    agent = (10, 8)
    assert view_gain(observed, passable, agent, 0) > 20
    assert view_gain(observed, passable, agent, 180) == 0
    observed[:] = True
    assert view_gain(observed, passable, agent, 0) == 0


def test_view_gain_does_not_count_cells_behind_a_known_wall():
    observed, passable = room()
    agent = (10, 3)
    open_gain = view_gain(observed, passable, agent, 0)
    observed[:, 5] = True
    passable[:, 5] = False  # a known wall two cells ahead
    assert open_gain > 20 and view_gain(observed, passable, agent, 0) == 0


def test_best_look_turns_to_the_unknown_side_and_skips_a_look_with_nothing_new():
    observed, passable = room()
    observed[:, :10] = True
    observed[:10, :] = True  # unknown: only the lower right quarter
    agent = (9, 9)
    assert best_look(observed, passable, agent, heading=180, min_gain=4) in (0, 90)
    observed[:] = True
    assert best_look(observed, passable, agent, heading=180, min_gain=4) is None


def test_frontier_leg_walks_to_the_nearest_known_cell_next_to_unknown_space():
    observed = np.zeros((10, 10), bool)
    observed[:, :6] = True
    passable = np.ones((10, 10), bool)
    leg = frontier_leg(passable, observed, (5, 1))
    assert leg and leg[-1] == (5, 5)
    assert frontier_leg(passable, np.ones((10, 10), bool), (5, 1)) == []


def test_the_search_is_set_from_the_world_config_and_a_wrong_key_is_named():
    from pathlib import Path

    import pytest

    from film_pip.config import ConfigError, load_config

    config = Path(__file__).resolve().parent.parent / "configs" / "alfred-nav-pip.yaml"
    cfg = load_config(config, ["world.search.look_min_gain=0", "world.search.until_found=false"])
    assert cfg.world.search.look_min_gain == 0 and not cfg.world.search.until_found
    with pytest.raises(ConfigError, match="look_gain"):
        load_config(config, ["world.search.look_gain=3"])
