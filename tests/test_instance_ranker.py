"""The instance ranker: which instance of the goal type the step means (adapters/film/instance_ranker.py),
its training on ALFRED's train split (adapters/alfred/ranker_training.py) and its use in the FILM slot."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from adapters.film.conventions import MOVE_AHEAD, ROTATE_LEFT, ROTATE_RIGHT
from adapters.film.instance_ranker import FEATURES, InstanceRanker, InstanceRankerModel, candidate_features, \
    goal_instances
from film_pip.types import PlanRequest

NAMES = ["free", "obstacle", "agent", "unknown", "apple", "dining table", "sink basin"]
DATA = Path(__file__).parent / "data" / "alfred"


def _request(heading=0, walls=()):
    labels = np.zeros((16, 16), np.int64)
    passable = np.ones((16, 16), bool)
    labels[8, 13] = labels[8, 2] = 4  # an apple ahead of the agent (+column) and one behind it
    labels[9, 13] = 6  # a sink under the one ahead
    for r, c in walls:
        labels[r, c], passable[r, c] = 1, False
    passable[labels == 4] = False
    return PlanRequest(labels=labels, label_names=NAMES, passable=passable, agent=(8, 8), instruction="",
                       heading=heading)


def _parts(request):
    fine = np.kron(request.labels == 4, np.ones((5, 5))).astype(np.float32)
    return goal_instances(fine)


def test_features_read_each_instance_from_where_the_agent_stands_and_what_the_words_name():
    request = _request()
    parts, n = _parts(request)
    assert n == 2
    f = candidate_features(request, "Apple", parts, n, "Walk to the sink.", "Pick up the apple.", radius_cells=1)
    col = {name: i for i, name in enumerate(FEATURES)}
    ahead = int(parts[8, 13]) - 1
    behind = 1 - ahead
    assert f.shape == (2, len(FEATURES))
    assert f[ahead, col["ahead_m"]] == pytest.approx(1.25) and f[behind, col["ahead_m"]] == pytest.approx(-1.5)
    assert f[ahead, col["named_near_step"]] == 1 and f[behind, col["named_near_step"]] == 0
    assert f[ahead, col["named_near_next"]] == 0  # "apple" is the goal itself, not a neighbour
    assert f[ahead, col["is_nearest"]] == 1 and f[behind, col["is_nearest"]] == 0
    turned = candidate_features(_request(heading=180), "Apple", parts, n, "Walk to the sink.", "", radius_cells=1)
    assert turned[ahead, col["ahead_m"]] == pytest.approx(-1.25)  # facing the other way: the same apple is behind


def test_an_instance_walled_off_is_unreachable_and_no_longer_the_nearest():
    walls = [(r, c) for r in range(16) for c in (11,)]
    request = _request(walls=walls)
    parts, n = _parts(request)
    f = candidate_features(request, "Apple", parts, n, "", "", radius_cells=1)
    ahead, col = int(parts[8, 13]) - 1, {name: i for i, name in enumerate(FEATURES)}
    assert f[ahead, col["walk_m"]] == 15.0 and f[ahead, col["is_nearest"]] == 0


def _prefers_far_ranker(strength: float) -> InstanceRankerModel:
    """A ranker whose score is ``strength`` for every instance that is not the nearest walk, 0 for the nearest."""
    model = InstanceRankerModel(hidden=4, text_proj=2, dropout=0.0)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
        model.score[0].weight[0, FEATURES.index("is_nearest")] = -strength
        model.score[0].bias[0] = strength
        model.score[3].weight[0, 0] = 1.0
        model.score[5].weight[0, 0] = 1.0
    return model


def test_probabilities_follow_the_model_and_sum_to_one():
    request = _request()
    parts, n = _parts(request)
    far = int(parts[8, 2]) - 1
    sure = InstanceRanker(_prefers_far_ranker(5.0)).probabilities(request, "Apple", parts, n, "go", "")
    unsure = InstanceRanker(_prefers_far_ranker(0.0)).probabilities(request, "Apple", parts, n, "go", "")
    assert sure.sum() == pytest.approx(1.0) and sure[far] > 0.99
    assert unsure == pytest.approx([0.5, 0.5])


def _apples_slot(tmp_path, strength, confidence=0.8, apples=((120, 150), (120, 20))):
    from adapters.film.arrival import ArrivalConfig
    from adapters.film.planner import FILMPlanner
    from film_pip.planners.fmm import FMMPlanner
    from tests.test_film_slot import inputs

    folder = tmp_path / f"ranker-{strength}"
    _prefers_far_ranker(strength).save_pretrained(folder)
    slot = FILMPlanner(FMMPlanner(), arrival=ArrivalConfig(instance_ranker=str(folder), ranker_confidence=confidence))
    slot.reset({"instruction": "Turn around and go to the apple.", "categories": ["Apple"], "goal_type": "Apple"})
    inp = inputs((120, 120), 0.0)
    inp["sem_map_pred"] = np.zeros((1, 240, 240), np.float32)
    for r, c in apples:
        inp["goal"][r - 2:r + 3, c - 2:c + 3] = 1.0
    inp["sem_map_pred"][0] = inp["goal"]
    inp["found_goal"] = 1
    return slot, slot.plan(inp)


def test_the_slot_walks_to_the_rankers_instance_only_when_it_is_sure(tmp_path):
    slot, action = _apples_slot(tmp_path, 5.0)  # sure of the apple behind: turn towards it
    assert slot.stats["ranker_overrides"] == 1 and action in (ROTATE_LEFT, ROTATE_RIGHT)
    slot, action = _apples_slot(tmp_path, 0.0)  # a coin toss: the plan's own (nearest) apple, ahead
    assert slot.stats["ranker_overrides"] == 0 and action == MOVE_AHEAD
    slot, action = _apples_slot(tmp_path, 5.0, confidence=1.0)  # sure, but not as sure as asked
    assert slot.stats["ranker_overrides"] == 0 and action == MOVE_AHEAD
    slot, action = _apples_slot(tmp_path, 5.0, apples=((120, 150),))  # one apple: nothing to choose
    assert slot.stats["ranker_overrides"] == 0 and action == MOVE_AHEAD


def test_ranker_training_learns_writes_whole_and_never_overwrites(tmp_path):
    from adapters.alfred.ranker_training import main

    out = tmp_path / "ranker"
    main(["--out", str(out), "--alfred-root", str(DATA), "--epochs", "15", "--learning-rate", "0.01"])
    record = json.loads((out / "training.json").read_text())
    assert record["examples"] > 0 and record["log"][-1]["loss"] < record["log"][0]["loss"]
    assert not (tmp_path / "ranker.partial").exists()
    ranker = InstanceRanker.load(str(out))
    assert ranker.model.config.feature_mean is not None and len(ranker.model.config.feature_mean) == len(FEATURES)
    with pytest.raises(SystemExit, match="exists"):
        main(["--out", str(out), "--alfred-root", str(DATA), "--epochs", "1"])
    with pytest.raises(ValueError, match="not an instance ranker"):
        InstanceRanker.load(str(tmp_path))


def _counter_row(heading):
    """A wall row with a sink and an apple either side of it, the agent on the floor facing the sink."""
    labels = np.zeros((12, 16), np.int64)
    labels[:4] = 1
    labels[3, 9] = labels[3, 3] = 4  # one apple touches the sink, one stands 1.25 m from it
    labels[3, 8] = 6
    return PlanRequest(labels=labels, label_names=NAMES, passable=labels == 0, agent=(4, 8), instruction="",
                       heading=heading)


@pytest.mark.parametrize("heading", [270, 90])
def test_relation_features_put_the_instance_on_the_side_the_words_name(heading):
    from adapters.film.instance_ranker import side_sign

    assert side_sign("the counter to the left of the sink") == 1 and side_sign("the far right cabinet") == -1
    assert side_sign("turn left and walk to the sink") == 0  # a turn is not a side
    request = _counter_row(heading)
    parts, n = _parts(request)
    col = {name: i for i, name in enumerate(FEATURES)}
    left = candidate_features(request, "Apple", parts, n, "Go to the apple left of the sink.", "", radius_cells=1)
    right = candidate_features(request, "Apple", parts, n, "Go to the apple right of the sink.", "", radius_cells=1)
    touching = int(parts[3, 9]) - 1
    far = 1 - touching
    assert left[touching, col["touching_step"]] == 1 and left[far, col["touching_step"]] == 0
    assert left[far, col["named_m_step"]] > left[touching, col["named_m_step"]]
    assert left[touching, col["named_m_next"]] == 6.0  # the next step names nothing
    # for a viewer facing the sink the two apples stand on opposite sides, whatever way the agent faces
    facing = candidate_features(_counter_row(270), "Apple", parts, n, "", "", radius_cells=1)
    side = np.sign(facing[:, col["left_m"]])  # the agent stands where a viewer of the sink does
    assert side[touching] == -side[far] != 0
    assert np.sign(left[:, col["side_of_named_step"]]).tolist() == side.tolist()
    assert np.sign(right[:, col["side_of_named_step"]]).tolist() == (-side).tolist()
    assert left[:, col["side_of_named_next"]].tolist() == [0.0, 0.0]


def test_the_shipped_rankers_read_their_own_features():
    request = _request()
    parts, n = _parts(request)
    for spec, width in (("builtin:alfred-train", 15), ("builtin:alfred-relations", len(FEATURES))):
        ranker = InstanceRanker.load(spec)
        assert ranker.model.config.feature_dim == width
        p = ranker.probabilities(request, "Apple", parts, n, "Walk to the sink.", "Pick up the apple.")
        assert p.shape == (2,) and p.sum() == pytest.approx(1.0)
