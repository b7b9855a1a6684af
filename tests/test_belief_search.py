"""Belief search: PIP inpaints the path around a goal channel it is given, and the room prior that
gives one while the goal object is unseen (adapters/film/room_prior.py)."""

import numpy as np
import pytest
import torch

from adapters.compile.world import CompileWorld, CompileWorldConfig
from adapters.film.room_prior import RoomPrior
from film_pip.config import DataConfig
from film_pip.models.pipeline_pip import PIPPipeline
from film_pip.types import PlanRequest


@pytest.fixture()
def tiny_pipe(tiny_model_cfg, onehot_encoder):
    data = CompileWorld(CompileWorldConfig(size=(8, 8))).training_set(DataConfig(episodes=8, seed=0))
    return PIPPipeline.create(tiny_model_cfg, onehot_encoder, data.vocabulary, data.size), data


@pytest.mark.parametrize("steps, scheduler", [(5, "ddim"), (4, "dpm")])
def test_known_channel_is_kept_and_steers_the_painted_path(tiny_pipe, steps, scheduler):
    pipe, data = tiny_pipe
    ids = torch.from_numpy(data.labels[:2].astype("int64"))
    known = torch.zeros((2, 2, 8, 8))
    known[:, 1] = -1.0
    known[0, 1, 6, 6] = known[1, 1, 1, 2] = 1.0
    mask = torch.zeros((2, 2, 1, 1), dtype=torch.bool)
    mask[:, 1] = True
    seen = []
    pipe.unet.register_forward_pre_hook(lambda m, args: seen.append(args[0][:, -1].clone()))
    run = lambda **kw: pipe(ids, ["Go to the apple."] * 2, steps, generator=torch.Generator().manual_seed(0),  # noqa: E731
                            scheduler=scheduler, **kw)[0]
    free = run()
    n_free = len(seen)
    given = run(known=known, known_mask=mask)
    assert torch.equal(given[:, 1], known[:, 1])  # the goal channel comes back as given
    assert not torch.allclose(given[:, 0], free[:, 0])  # and the path was painted around it
    # every step saw the known channel at that step's noise level: never the free run's own estimate
    assert any(not torch.allclose(a, b) for a, b in zip(seen[:n_free], seen[n_free:]))
    whole = run(known=known)  # no mask: every channel is known
    assert torch.equal(whole, known.clamp(-1, 1))


def _request(instruction="walk to the counter", observed_cols=6):
    names = ["free", "obstacle", "agent", "unknown", "counter top", "apple", "sofa"]
    labels = np.zeros((10, 10), np.int64)
    labels[2, 1:4] = 4  # a counter top, seen at row 2
    labels[8, 1] = 6  # a sofa
    observed = np.zeros((10, 10), bool)
    observed[:, :observed_cols] = True
    labels[~observed] = 3
    labels[5, 5] = 2
    return PlanRequest(labels=labels, label_names=names, passable=np.ones((10, 10), bool), agent=(5, 5),
                       instruction=instruction, observed=observed)


def test_room_prior_paints_the_unseen_cell_beside_what_the_instruction_names():
    prior = RoomPrior(near={"Apple": {"Sofa": 0.2}}, radius_cells=2)
    named = prior.goal_channel(_request("walk to the counter", observed_cols=4), "Apple", sigma=1.0)
    peak = np.unravel_index(np.argmax(named), named.shape)
    assert peak[1] >= 4 and abs(peak[0] - 2) <= 2  # unobserved, within 2 cells of the counter
    assert named.max() == pytest.approx(1.0)
    # not named: the prior's share decides; the sofa (row 8, col 1) has unobserved cells only to col 3
    other = prior.goal_channel(_request("go and find it", observed_cols=3), "Apple", sigma=1.0)
    peak = np.unravel_index(np.argmax(other), other.shape)
    assert peak[1] == 3 and abs(peak[0] - 8) <= 2
    # cases that must not paint: nothing weighs, everything observed, no goal type
    assert RoomPrior(near={}, radius_cells=2).goal_channel(_request("go and find it"), "Apple", 1.0) is None
    assert prior.goal_channel(_request(observed_cols=10), "Apple", 1.0) is None
    assert prior.goal_channel(_request(), None, 1.0) is None
    # the goal type never weighs itself, and labels that are not objects never do
    w = RoomPrior(near={"CounterTop": {"Apple": 0.5}}, radius_cells=1).weights(
        "CounterTop", _request().label_names, "the counter, free and unknown")
    assert list(w) == [0, 0, 0, 0, 0, 0.5, 0]


def test_room_prior_loads_the_shipped_table_and_names_a_bad_file(tmp_path):
    prior = RoomPrior.load("builtin:alfred-train")
    assert prior.scenes > 1000 and 0 < prior.near["Apple"]["CounterTop"] <= 1
    assert "FloorPlan20" in prior.source  # the holdout floor plans stayed out
    bad = tmp_path / "p.json"
    bad.write_text("{")
    with pytest.raises(ValueError, match="p.json: not a room prior"):
        RoomPrior.load(str(bad))
    prior.save(tmp_path / "again.json")
    assert RoomPrior.load(str(tmp_path / "again.json")).near == prior.near


def test_slot_gives_the_prior_goal_only_while_the_goal_is_unseen():
    from adapters.film.planner import FILMPlanner
    from adapters.film.search import SearchConfig
    from tests.test_film_slot import inputs, known_goal_recorder

    backend = known_goal_recorder()
    slot = FILMPlanner(backend, SearchConfig(room_prior="builtin:alfred-train"))
    slot.reset({"instruction": "walk to the sink", "categories": ["Sink", "CounterTop"], "goal_type": "Apple"})
    inp = inputs((122, 122), 0.0)
    inp["exp_pred"][:, 170:] = 0.0
    inp["sem_map_pred"] = np.zeros((2, 240, 240), np.float32)
    inp["sem_map_pred"][1, 100:110, 160:170] = 1.0  # a counter top beside the unknown
    slot.plan(inp)
    assert backend.known and backend.known[0] is not None and backend.known[0].max() == pytest.approx(1.0)
    found = dict(inp, goal=np.zeros((240, 240), np.float32), found_goal=1)
    found["goal"][105, 150] = 1.0
    slot.plan(found)
    assert backend.known[-1] is None


def test_pip_planner_returns_the_goal_channel_a_request_gives():
    from film_pip.planners.pip import PIPConfig, PIPPlanner

    from tests.conftest import TINY_MODEL
    from film_pip.config import PIPModelSection
    from film_pip.text_encoders.onehot import OneHotEncoder

    data = CompileWorld(CompileWorldConfig(size=(8, 8))).training_set(DataConfig(episodes=8, seed=0))
    pipe = PIPPipeline.create(PIPModelSection(**TINY_MODEL), OneHotEncoder(), data.vocabulary, data.size)
    planner = PIPPlanner(PIPConfig(num_inference_steps=3), pipeline=pipe)
    goal = np.zeros((8, 8))
    goal[6, 1] = 1.0
    request = PlanRequest(labels=data.labels[0].astype(np.int64), label_names=list(data.vocabulary),
                          passable=np.ones((8, 8), bool), agent=(1, 1), instruction="Go to the apple.",
                          known_goal=goal)
    plan = planner.plan(request)
    assert np.allclose(plan.goal_map, goal, atol=1e-6)
    request.known_goal = None
    assert not np.allclose(planner.plan(request).goal_map, goal, atol=1e-3)
