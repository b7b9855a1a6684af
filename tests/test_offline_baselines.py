"""The Table 2 offline-RL baselines (issue 33): the expert data exported through d3rlpy, each algorithm
trained a few steps and planning through the slot, fp16 checkpoints, and refused moves counted."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adapters.compile.task import CompileTask
from adapters.compile.world import CompileWorld, CompileWorldConfig
from film_pip.config import DataConfig, OnTheFlyConfig, load_config
from film_pip.grid import step_cell
from film_pip.offline_dataset import expert_dataset, load_dataset, save_dataset
from film_pip.planners import build_planner
from film_pip.planners.grid_encoder import MOVE_DIRECTIONS, grid_observation, nearest_move
from film_pip.training import train

from adapters.compile.evaluate import evaluate


def _cfg(tmp_path, kind: str, setting: str = "mo1g", **over):
    base = "configs/compile-mo1g.yaml" if setting == "mo1g" else "configs/compile-p-mo2g.yaml"
    items = {"planner.type": kind, "planner.size": "paper", "planner.checkpoint": "null",
             "data.episodes": 40, "train.max_steps": 30, "train.eval_every": 15, "train.eval_episodes": 4,
             "train.batch_size": 16, "train.num_threads": 1, "train.output_dir": str(tmp_path / kind),
             "onthefly.retries": 0, **over}
    return load_config(base, [f"{k}={v}" for k, v in items.items()])


def test_export_replays_to_the_expert_trajectory(tmp_path):
    world = CompileWorld(CompileWorldConfig(setting="p-mo2g", mark_visited=True))
    data = DataConfig(episodes=12, seed=3)
    path = tmp_path / "d.h5"
    save_dataset(expert_dataset(world.expert_rollouts(data, log=lambda _: None), world.vocabulary()), path)
    dataset = load_dataset(path)
    episodes = world.generate(12, 3, data.phrasings)
    assert len(dataset.episodes) == len(episodes)
    for stored, ep in zip(dataset.episodes, episodes):
        task = CompileTask(ep, mark_visited=True)
        expert = task.expert_path()
        for k, move in enumerate(np.asarray(stored.actions).ravel().tolist()):
            np.testing.assert_array_equal(stored.observations[k], grid_observation(task.plan_request(),
                                                                                   world.vocabulary()))
            task.step(int(move))
        assert task.trajectory == expert and task.success
        assert float(np.asarray(stored.rewards).ravel()[-1]) == 1.0
        assert np.all(np.asarray(stored.rewards).ravel()[:-1] < 0)
    # off-path rollouts start where a detour left the agent, off the expert's path
    detoured = list(world.expert_rollouts(DataConfig(episodes=12, seed=3, offpath_states=1), log=lambda _: None))
    assert len(detoured) > len(episodes)
    starts = {tuple(ep.agent) for ep in episodes}
    assert any(r and r[0][0].agent not in starts for r in detoured)


def test_continuous_moves_decode_to_the_nearest_move():
    np.testing.assert_array_equal(nearest_move(MOVE_DIRECTIONS), [0, 1, 2, 3])
    np.testing.assert_array_equal(nearest_move([[0.9, 0.3], [-0.2, -0.7], [0.1, 0.8]]), [1, 2, 3])
    assert nearest_move([[0.2, 0.9]])[0] != 1  # mostly right, a little down: not down


def test_observation_names_the_target_and_reference():
    world = CompileWorld(CompileWorldConfig(setting="p-mo2g"))
    ep = world.generate(1, 5, "canonical")[0]
    obs = grid_observation(CompileTask(ep).plan_request(), world.vocabulary())
    vocab = world.vocabulary()
    assert obs.dtype == np.uint8 and obs.shape == (4, *ep.size)
    assert np.all(obs[1] == vocab.index(ep.target) + 1) and np.all(obs[2] == vocab.index(ep.reference) + 1)
    assert 1 <= obs[3, 0, 0] <= 8
    other = world.generate(1, 6, "canonical")[0]
    assert not np.array_equal(obs[1], grid_observation(CompileTask(other).plan_request(), vocab)[1]) or \
        other.target == ep.target


@pytest.mark.parametrize("kind", ["bc", "cql", "td3bc", "iql", "dt", "dp", "dd"])
def test_each_baseline_trains_and_plans_through_the_slot(tmp_path, kind):
    cfg = _cfg(tmp_path, kind)
    final = train(cfg, progress=False, log=lambda _: None)
    log = [json.loads(line) for line in (tmp_path / kind / "log.jsonl").read_text().splitlines()]
    # d3rlpy's fits log once per call (train.eval_every steps); the diffusion loop every 25 steps
    assert [r["step"] for r in log if "step" in r] == ([25] if kind in ("dp", "dd") else [15, 30])
    assert [r["eval"]["step"] for r in log if "eval" in r] == [15, 30]
    meta = json.loads((final / "planner_config.json").read_text())
    assert meta["training"]["steps"] == 30
    planner = build_planner({"type": kind, "checkpoint": str(final), "size": "paper"})
    world = CompileWorld(cfg.world)
    episodes = world.generate(6, 77, "canonical")
    summary = evaluate(planner, episodes, OnTheFlyConfig(replan_every=1, retries=0), batch_size=6,
                       progress=False, make_task=world.make_task)
    assert summary["episodes"] == 6
    # the reloaded fp16 checkpoint gives the trained network's moves
    fresh = build_planner({"type": kind, "checkpoint": str(final), "size": "paper"})
    request = CompileTask(episodes[0]).plan_request()
    fresh.reset(), planner.reset()  # the diffusion baselines draw noise: the same seed, the same plan
    assert fresh.plan(request).actions == planner.plan(request).actions
    if kind not in ("dp", "dd"):
        assert len(planner.plan(request).actions) == 1  # a policy: one move per call


def test_training_refuses_an_earlier_run_and_resumes(tmp_path):
    cfg = _cfg(tmp_path, "bc", **{"train.eval_every": 10})
    train(cfg, progress=False, log=lambda _: None)
    with pytest.raises(Exception, match="already holds a run"):
        train(cfg, progress=False, log=lambda _: None)
    notes = []
    longer = _cfg(tmp_path, "bc", **{"train.eval_every": 10, "train.max_steps": 40})
    train(longer, resume=True, progress=False, log=notes.append)
    assert any("resumed from" in n and "checkpoint-30" in n for n in notes)
    steps = [json.loads(line).get("step") for line in (tmp_path / "bc" / "log.jsonl").read_text().splitlines()]
    assert [s for s in steps if s] == [10, 20, 30, 40]


def test_a_move_into_a_known_obstacle_is_refused_and_counted(tmp_path):
    cfg = _cfg(tmp_path, "bc", **{"train.max_steps": 15, "train.eval_every": 0})
    planner = build_planner({"type": "bc", "checkpoint": str(train(cfg, progress=False, log=lambda _: None)),
                             "size": "paper"})
    world = CompileWorld(cfg.world)
    for ep in world.generate(20, 91, "canonical"):
        task = CompileTask(ep)
        move = planner.plan(task.plan_request()).actions[0]
        cell = step_cell(task.agent, move)
        if not (0 <= cell[0] < ep.size[0] and 0 <= cell[1] < ep.size[1]) or cell == task.target_cell:
            continue
        if any(tuple(o.cell) == cell for o in ep.objects):
            continue
        blocked = ep.model_copy(update={"obstacles": [*ep.obstacles, cell]})
        break
    else:
        pytest.skip("no episode whose first move can be walled off")
    out = tmp_path / "r.jsonl"
    summary = evaluate(planner, [blocked], OnTheFlyConfig(replan_every=1, retries=0), batch_size=1,
                       progress=False, make_task=world.make_task, output=out)
    line = json.loads(out.read_text().splitlines()[0])
    assert line["refused_moves"] >= 1 and line["success"] is False
    assert summary["refused_moves"] >= 1 and summary["executed_sr"] == 0.0


def test_the_decision_transformer_reads_the_episode_so_far(tmp_path):
    cfg = _cfg(tmp_path, "dt", **{"train.max_steps": 10, "train.eval_every": 0})
    planner = build_planner({"type": "dt", "checkpoint": str(train(cfg, progress=False, log=lambda _: None)),
                             "size": "paper"})
    task = CompileTask(CompileWorld(cfg.world).generate(1, 5, "canonical")[0])
    first = planner.plan(task.plan_request())
    task.step(first.actions[0])
    second = planner.plan(task.plan_request(previous=first))
    assert second.memory is first.memory and len(first.memory._observations) == 2
    assert planner.plan(task.plan_request()).memory is not first.memory  # a new episode, a new history


def test_sequence_examples_pad_with_stop_and_the_target_cell():
    from film_pip.diffusion_1d_training import sequence_examples
    from film_pip.models.modeling_diffusion_1d import STOP

    world = CompileWorld(CompileWorldConfig())
    rollouts = list(world.expert_rollouts(DataConfig(episodes=3, seed=4), log=lambda _: None))
    ex = sequence_examples(rollouts, world.vocabulary(), horizon=16)
    assert len(ex["obs"]) == sum(len(r) for r in rollouts)
    first = rollouts[0]
    n = len(first)
    moves, cells = ex["moves"][0], ex["cells"][0]
    assert moves[:n].tolist() == [m for _, m in first][:16] and all(m == STOP for m in moves[n:])
    cell = first[0][0].agent
    for k, m in enumerate(moves.tolist()):
        assert tuple(cells[k]) == cell
        if m != STOP:
            cell = step_cell(cell, m)
    if n < 16:  # the plan has ended: the padding sits on the target
        assert tuple(cells[-1]) == CompileTask(world.generate(3, 4, "train")[0]).target_cell


def test_the_decision_diffuser_starts_at_the_agents_cell(tmp_path):
    cfg = _cfg(tmp_path, "dd", **{"train.max_steps": 5, "train.eval_every": 0, "train.checkpoint_every": 5})
    planner = build_planner({"type": "dd", "checkpoint": str(train(cfg, progress=False, log=lambda _: None)),
                             "size": "paper"})
    import torch

    from film_pip.models.modeling_diffusion_1d import cells_to_unit

    request = CompileTask(CompileWorld(cfg.world).generate(1, 8, "canonical")[0]).plan_request()
    obs = torch.from_numpy(grid_observation(request, planner.vocabulary)[None])
    x = planner.sample(obs, torch.tensor([request.agent]), request.shape)
    torch.testing.assert_close(x[0, :, 0], cells_to_unit(torch.tensor(request.agent), *request.shape))


def test_the_strong_size_tells_the_encoder_where_the_target_is(tmp_path):
    from film_pip.planners.grid_encoder import GridIdEncoderFactory

    world = CompileWorld(CompileWorldConfig())
    ep = world.generate(1, 3, "canonical")[0]
    obs = grid_observation(CompileTask(ep).plan_request(), world.vocabulary())
    other = obs.copy()
    other[1] = next(i for i in np.unique(obs[0]) if i not in (0, obs[1, 0, 0]))  # another label as the target
    import torch

    enc = GridIdEncoderFactory(vocabulary_size=len(world.vocabulary()), target_match=True).create(obs.shape)
    width = enc.trunk.convs[0].in_channels
    assert width == 4 * 8 + 2 * 8 + 2
    cfg = _cfg(tmp_path, "bc", **{"planner.size": "strong", "train.max_steps": 4, "train.eval_every": 0,
                                  "train.checkpoint_every": 4})
    planner = build_planner({"type": "bc", "checkpoint": str(train(cfg, progress=False, log=lambda _: None))})
    assert len(planner.plan(CompileTask(ep).plan_request()).actions) == 1
    with torch.no_grad():
        a, b = enc(torch.from_numpy(obs[None])), enc(torch.from_numpy(other[None]))
    assert not torch.equal(a, b)


SHIPPED = ["bc-mo1g", "bc-p-mo2g", "cql-mo1g", "cql-p-mo2g", "dt-mo1g", "dt-p-mo2g", "iql-mo1g", "iql-p-mo2g",
           "td3bc-mo1g", "td3bc-p-mo2g"]
REPORTED_EPISODES = {"mo1g": "mo1g-canonical-n1000-seed100", "p-mo2g": "p-mo2g-canonical-n1000-seed200"}


@pytest.mark.parametrize("name", SHIPPED)
def test_the_shipped_baselines_replay_their_reported_episodes(name, tmp_path):
    """``film-pip eval configs/<baseline>-<setting>.yaml`` plans with ``builtin:<baseline>-<setting>`` and walks
    the reported trajectories of its Table 2 row (benchmarks/results/runs/), episode for episode."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / f"configs/{name}.yaml")
    assert cfg.planner.checkpoint == f"builtin:{name}"
    world = CompileWorld(cfg.world)
    setting, kind = name.split("-", 1)[1], name.split("-")[0]
    reported = (root / "benchmarks" / "results" / "runs" / f"{setting}-{kind}-strong.jsonl").read_text().splitlines()
    want = {r["id"]: (r["success"], r["trajectory"]) for r in map(json.loads, reported)}
    # the first episodes (8 for DT, which reads its whole context one episode at a time; else 30) and the first
    # 3 reported successes: the replay checks both outcomes, also for the rows that succeed on a few percent
    episodes = list(world.read(root / "benchmarks" / "episodes" / f"{REPORTED_EPISODES[setting]}.jsonl"))
    wins = [e.id for e in episodes if want[e.id][0]][:3]
    first = 8 if kind == "dt" else 30
    episodes = [e for k, e in enumerate(episodes) if k < first or e.id in wins]
    out = tmp_path / "r.jsonl"
    evaluate(build_planner(cfg.planner), episodes, cfg.onthefly, batch_size=cfg.eval.batch_size, progress=False,
             make_task=world.make_task, output=out)
    got = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(got) == len(episodes) and all((r["success"], r["trajectory"]) == want[r["id"]] for r in got)
    assert 0 < sum(r["success"] for r in got) < len(got)


@pytest.mark.parametrize("name", ["dp-mo1g", "dd-mo1g", "dp-p-mo2g", "dd-p-mo2g"])
def test_the_shipped_diffusion_baselines_load_from_their_configs_and_plan(name):
    """Their noise is drawn per batch, so their reported episodes replay only in the reported batches; here the
    shipped fp16 folders load through the configs and plan moves that start at the agent."""
    cfg = load_config(f"configs/{name}.yaml")
    assert cfg.planner.checkpoint == f"builtin:{name}"
    world = CompileWorld(cfg.world)
    requests = [CompileTask(e).plan_request() for e in world.generate(4, 5, "canonical")]
    plans = [build_planner(cfg.planner).plan(r) for r in requests]
    assert all(p.waypoints[0] == r.agent and len(p.actions) <= cfg.planner.horizon for p, r in zip(plans, requests))
    assert all(a in range(4) for p in plans for a in p.actions)
    # the weak rows (DD on P-MO2G: 18 % executed SR) may decode no move for a state; none of them for all four
    assert any(p.actions for p in plans)
