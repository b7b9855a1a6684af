"""The pick-and-place baselines on the Kuka world (issue 33, Table 3's CQL row): the export's moves, painted,
read back by psi as the expert's; a few steps of training through ``film-pip train``; play in pybullet."""

from __future__ import annotations

import json
import random

import numpy as np
import pytest

from adapters.kuka.canvas import cell_of, footprint, label_name
from adapters.kuka.episodes import generate_episode
from adapters.kuka.expert import TABLE
from adapters.kuka.psi import read_plan
from adapters.kuka.training import expert_states, recovery_states
from adapters.kuka.world import KukaWorld, KukaWorldConfig
from film_pip.config import DataConfig, load_config
from film_pip.offline_dataset import load_dataset, save_dataset
from film_pip.planners import build_planner
from film_pip.planners.pick_place import (MAX_TOKENS, PickPlaceBCPlanner, action_id, action_move, pick_place_dataset,
                                          pick_place_observation)
from film_pip.training import train

WORLD = KukaWorldConfig(instructions="onehot")


def _states(n: int = 12):
    """(blocks, sentences, constraints, top, bottom) of expert and recovery moves, both tasks and modes."""
    rng = random.Random(0)
    for i in range(n):
        task, mode = ("stack", "rearrange")[i % 2], ("single", "multi")[(i // 2) % 2]
        ep = generate_episode(task, mode, i, 4, "simple")
        for blocks, visible, sentences, top, bottom in expert_states(ep, rng, "onehot"):
            yield blocks, sentences, visible, top, bottom
        if mode == "multi":
            for blocks, top, bottom in recovery_states(ep, rng):
                yield blocks, list(ep.instructions), list(ep.constraints), top, bottom


def test_a_painted_move_reads_back_as_the_expert_move():
    world = KukaWorld(WORLD)
    planner = PickPlaceBCPlanner(PickPlaceBCPlanner.Config(), algo=object(), vocabulary=world.vocabulary(),
                                 objects=world.pick_place_objects())
    tabled = 0
    for blocks, sentences, visible, top, bottom in _states():
        request = world.view(blocks, sentences, visible)
        pick, place = label_name(top), None if bottom is TABLE else label_name(bottom)
        assert action_move(planner.objects, action_id(planner.objects, pick, place)) == (pick, place)
        plan = planner._paint(request, pick, place, 0.0)
        read_pick, read_cell = read_plan(plan.path_map, plan.goal_map, blocks)
        assert read_pick == top
        if bottom is TABLE:  # down on the table: a free 2 x 2 spot, as the expert's own is
            tabled += 1
            spot = {(read_cell[0] + a, read_cell[1] + b) for a in (0, 1) for b in (0, 1)}
            taken = {c for n, v in blocks.items() if n != top for c in footprint(*v[:2])}
            assert not spot & taken
        else:
            assert read_cell == cell_of(*blocks[bottom][:2])
    assert tabled > 0  # the recovery moves set cubes down on the table
    # a move onto another cube than the expert's reads back as that wrong cube: the paint is not ignored
    blocks, sentences, visible, top, bottom = next(s for s in _states() if s[4] is not TABLE)
    other = next(c for c in blocks if c not in (top, bottom))
    plan = planner._paint(world.view(blocks, sentences, visible), label_name(top), label_name(other), 0.0)
    assert read_plan(plan.path_map, plan.goal_map, blocks)[1] == cell_of(*blocks[other][:2]) != cell_of(*blocks[bottom][:2])


def test_observation_holds_labels_and_constraint_tokens_and_refuses_sentences():
    world = KukaWorld(WORLD)
    blocks, sentences, visible, *_ = next(_states(4))
    request = world.view(blocks, sentences, visible)
    obs = pick_place_observation(request, world.vocabulary())
    assert obs.shape == (1 + MAX_TOKENS, 24, 24) and obs.dtype == np.uint8
    voc = world.vocabulary()
    assert set(np.unique(obs[0])) <= {voc.index(n) + 1 for n in request.label_names}
    assert obs[1, 0, 0] == voc.index(request.instruction.split()[0]) + 1 and (obs[1] == obs[1, 0, 0]).all()
    with pytest.raises(ValueError, match="one-hot constraint tokens"):
        pick_place_observation(KukaWorld(KukaWorldConfig(instructions="language")).view(blocks, sentences, visible), voc)


def test_export_round_trips_through_d3rlpy(tmp_path):
    world = KukaWorld(WORLD)
    rollouts = list(world.pick_place_rollouts(DataConfig(episodes=10, seed=5, offpath_states=1), log=lambda _: None))
    path = tmp_path / "d.h5"
    save_dataset(pick_place_dataset(rollouts, world.vocabulary(), world.pick_place_objects()), path)
    stored = load_dataset(path)
    kept = [r for r in rollouts if r]
    assert len(stored.episodes) == len(kept)
    for ep, rollout in zip(stored.episodes, kept):
        moves = [action_move(world.pick_place_objects(), a) for a in ep.actions.ravel()]
        assert moves == [(pick, place) for _, pick, place in rollout]
        assert ep.rewards.ravel()[-1] == 1.0 and (ep.rewards.ravel()[:-1] < 0).all()


def test_dd_state_after_a_move_is_the_state_the_next_view_shows():
    from film_pip.planners.pick_place_dd import object_state, state_after

    world = KukaWorld(WORLD)
    objects = world.pick_place_objects()
    rollouts = [r for r in world.pick_place_rollouts(DataConfig(episodes=16, seed=6), log=lambda _: None) if len(r) > 1]
    onto, checked, kept = 0, 0, 0
    for rollout in rollouts:
        for (request, pick, place), (after, _, _) in zip(rollout, rollout[1:]):
            predicted = state_after(request, objects, pick, place, 3).reshape(-1, 3)
            seen = object_state(after, objects).reshape(-1, 3)
            p = objects.index(pick)
            # the picked cube shows where the move put it, within a cell (psi sets it a few millimetres off;
            # the table spot is the paint's, the expert's own is nearest the cube, so a few cells off)
            assert seen[p, 2] > 0 and np.abs(predicted[p, :2] - seen[p, :2]).max() < (2 if place else 8) / 23 * 2
            rest = [k for k, o in enumerate(objects) if o not in (pick, place)]
            kept += np.allclose(predicted[rest], seen[rest])  # the other cubes stay as they were
            checked += 1
            onto += place is not None
    # (a cube set down at the canvas's edge can shift which cells another shows: a few moves)
    assert checked > 10 and onto > 10 and kept >= 0.9 * checked
    # the state the current view shows is not the one a move leads to: the test can tell them apart
    request, pick, place = rollouts[0][0]
    assert not np.allclose(state_after(request, objects, pick, place, 3), object_state(request, objects))


@pytest.mark.parametrize("kind", ["pick_place_cql", "pick_place_bc", "pick_place_dd"])
def test_trains_a_few_steps_and_plays_in_pybullet(tmp_path, kind):
    cfg = load_config("configs/kuka-cql.yaml", [
        f"planner.type={kind}", "planner.size=paper", "data.episodes=30", "train.max_steps=6", "train.eval_every=3",
        "train.eval_episodes=1", "train.batch_size=8", "train.num_threads=1", f"train.output_dir={tmp_path / kind}"])
    final = train(cfg, log=lambda _: None, progress=False)
    info = json.loads((final / "planner_config.json").read_text())
    assert info["objects"] == KukaWorld(WORLD).pick_place_objects() and info["training"]["steps"] == 6
    assert len([json.loads(x) for x in (tmp_path / kind / "log.jsonl").read_text().splitlines() if "eval" in x]) == 2
    planner = build_planner(cfg.planner.model_copy(update={"checkpoint": str(final)}))
    world = KukaWorld(cfg.world)
    eps = [generate_episode("stack", "multi", i, 9, "simple") for i in range(2)]
    summary = world.evaluate(planner, eps, output=tmp_path / "r.jsonl", progress=False, log=lambda _: None)
    assert summary["episodes"] == 2 and 0.0 <= summary["satisfied_pct"] <= 100.0


def test_the_shipped_kuka_cql_meets_the_constraints_from_its_config(tmp_path):
    """``builtin:kuka-cql`` through ``configs/kuka-cql.yaml`` in pybullet: multi-mode episodes it never saw
    (100 % of seed 500's constraints met; with its weights lost it would pick and place at random)."""
    cfg = load_config("configs/kuka-cql.yaml", ["world.mode=multi"])
    assert cfg.planner.checkpoint == "builtin:kuka-cql"
    world = KukaWorld(cfg.world)
    eps = [generate_episode(task, "multi", i, 4321, "simple") for task in ("stack", "rearrange") for i in range(5)]
    summary = world.evaluate(build_planner(cfg.planner), eps, output=tmp_path / "r.jsonl", progress=False,
                             log=lambda _: None)
    assert summary["episodes"] == 10 and summary["satisfied_pct"] >= 80.0, summary


def test_the_shipped_kuka_dd_loads_from_its_config_and_paints_a_move():
    cfg = load_config("configs/kuka-dd.yaml", ["world.mode=multi"])
    assert cfg.planner.checkpoint == "builtin:kuka-dd"
    world = KukaWorld(cfg.world)
    blocks, sentences, visible, *_ = next(_states(4))
    plan = build_planner(cfg.planner).plan(world.view(blocks, sentences, visible))
    pick, cell = read_plan(plan.path_map, plan.goal_map, blocks)
    assert pick in blocks and plan.path_map.sum() > 0 and plan.goal_map.sum() > 0
