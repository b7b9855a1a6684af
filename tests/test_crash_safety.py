"""Result files after a kill -9: a cut last line, or a result whose metrics line never came, is repaired
and that episode runs again, so the summary is the clean run's."""

from __future__ import annotations

import json

import pytest

from adapters.compile.world import CompileWorld, CompileWorldConfig
from film_pip.episode_files import untimed
from film_pip.planners.oracle import OraclePlanner


def _alfred():
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.planners.expert import ExpertPlanner

    world = AlfredNavWorld(AlfredNavWorldConfig())
    return world, ExpertPlanner(), world.example_episodes(4)


def _compile():
    world = CompileWorld(CompileWorldConfig(setting="mo1g", size=(8, 8), max_steps=24))
    return world, OraclePlanner(), world.generate(4, 7)


@pytest.mark.parametrize("make", [_compile, _alfred], ids=["compile (own loop)", "alfred (shared loop)"])
def test_a_killed_runs_result_files_are_repaired_and_its_lost_episodes_rerun(tmp_path, make):
    world, planner, episodes = make()
    clean = world.evaluate(planner, episodes, output=tmp_path / "clean.jsonl", progress=False, log=lambda _: None)
    results = (tmp_path / "clean.jsonl").read_text().splitlines(keepends=True)
    metrics = (tmp_path / "clean.metrics.jsonl").read_text().splitlines(keepends=True)
    assert len(results) == len(metrics) == 4
    lost_metrics = json.loads(results[1])["id"]
    # the kill: the last result cut in the middle, and one result's metrics line never written
    (tmp_path / "r.jsonl").write_text("".join(results[:3]) + results[3][: len(results[3]) // 2])
    (tmp_path / "r.metrics.jsonl").write_text("".join(m for m in metrics if json.loads(m)["id"] != lost_metrics))
    logs: list[str] = []
    again = world.evaluate(planner, episodes, output=tmp_path / "r.jsonl", progress=False, log=logs.append)
    # the cut result's metrics line and the result whose metrics never came are both without their pair
    assert any("repaired" in m and "1 cut line" in m and "2 result(s) without their pair" in m for m in logs)
    assert untimed(again) == untimed(clean)
    rows = [json.loads(line) for line in (tmp_path / "r.jsonl").read_text().splitlines()]
    side = [json.loads(line) for line in (tmp_path / "r.metrics.jsonl").read_text().splitlines()]
    assert sorted(r["id"] for r in rows) == sorted(m["id"] for m in side) == sorted(e.id for e in episodes)
    # and a third run finds nothing to repair or rerun
    logs.clear()
    world.evaluate(planner, episodes, output=tmp_path / "r.jsonl", progress=False, log=logs.append)
    assert not any("repaired" in m for m in logs)
    assert len((tmp_path / "r.jsonl").read_text().splitlines()) == 4


def test_a_result_file_resumes_only_under_the_config_that_began_it(tmp_path):
    from pathlib import Path

    from click.testing import CliRunner

    from film_pip.cli import main

    configs = Path(__file__).resolve().parents[1] / "configs"
    runner = CliRunner()
    eps = tmp_path / "e.jsonl"
    eps.write_text(runner.invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", "3", "--size", "8"]).output)
    args = ["--episodes", str(eps), "--output", str(tmp_path / "r.jsonl"), "--quiet"]
    base = ["eval", str(configs / "compile-mo1g.yaml"), "world.size=[8,8]"]
    res = runner.invoke(main, base + ["planner.type=oracle"] + args)
    assert res.exit_code == 0, res.output
    res = runner.invoke(main, base + ["planner.type=fmm"] + args)  # another planner into the same file
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert 'holds the results of another config (planner.type is "oracle" there, "fmm" here)' in res.output
    res = runner.invoke(main, base + ["planner.type=oracle"] + args)  # the same config resumes
    assert res.exit_code == 0 and "resuming: 3 episodes" in res.output
    stray = tmp_path / "stray.jsonl"
    stray.write_text('{"id": "x"}\n')
    res = runner.invoke(main, base + ["planner.type=oracle", "--episodes", str(eps), "--output", str(stray)])
    assert res.exit_code == 1 and "holds results of an unknown config" in res.output


def test_one_odd_episode_costs_only_itself(tmp_path):
    """A non-UTF-8 line and an episode of another size among the others: the rest all run."""
    from adapters.compile.episodes import episode_line

    world = CompileWorld(CompileWorldConfig(setting="mo1g", size=(8, 8), max_steps=24))
    small = world.generate(3, 7)
    odd = CompileWorld(CompileWorldConfig(setting="mo1g", size=(10, 10), max_steps=24)).generate(1, 8)[0]
    odd.id = "odd-size"
    path = tmp_path / "e.jsonl"
    path.write_bytes(episode_line(small[0]).encode() + b"\n" + b'{"id": "bad \xff byte"}\n'
                     + "".join(episode_line(e) + "\n" for e in (odd, *small[1:])).encode())
    items = list(world.read(path))
    assert "line 2: not UTF-8 text (byte 0xff at column 13)" in str(items[1])
    summary = world.evaluate(OraclePlanner(), items, output=tmp_path / "r.jsonl", progress=False, log=lambda _: None)
    assert summary["episodes"] == 4 and summary["invalid_lines"] == 1 and summary["executed_sr"] == 100.0


def test_a_corrupt_newest_checkpoint_falls_back_to_the_one_before(tmp_path):
    from film_pip.config import load_config
    from film_pip.training import RunFolderError, train
    from tests.conftest import tiny_config_dict

    raw = tiny_config_dict(tmp_path, **{"max_steps": 6, "checkpoint_every": 2})
    train(load_config(raw=raw), progress=False, log=lambda _: None)
    run = tmp_path / "run"
    assert sorted(p.name for p in run.glob("checkpoint-*")) == ["checkpoint-4", "checkpoint-6"]  # two kept
    weights = run / "checkpoint-6" / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:100])  # cut short, as by a full disk
    raw["train"]["max_steps"] = 8
    logs: list[str] = []
    train(load_config(raw=raw), resume=True, progress=False, log=logs.append)
    assert any("checkpoint-6: cannot be read" in m and "trying the checkpoint before it" in m for m in logs)
    assert any(m.startswith("resumed from") and "checkpoint-4 at step 4" in m for m in logs)
    for folder in run.glob("checkpoint-*"):
        (folder / "model.safetensors").write_bytes(b"")
    with pytest.raises(RunFolderError, match="no checkpoint can be read"):
        train(load_config(raw=raw), resume=True, progress=False, log=lambda _: None)


def test_a_huge_instruction_is_one_skipped_line_not_gigabytes(tmp_path):
    from adapters.compile.episodes import episode_line

    world = CompileWorld(CompileWorldConfig(setting="mo1g", size=(8, 8), max_steps=24))
    good, long = world.generate(2, 7)
    line = json.loads(episode_line(long))
    line["instruction"] = "go to the apple " * 200_000  # 3.2 MB: past the line limit, never parsed
    long_but_parsed = dict(line, id="long", instruction="go " * 1000)
    path = tmp_path / "e.jsonl"
    path.write_text("\n".join([episode_line(good), json.dumps(line), json.dumps(long_but_parsed)]) + "\n")
    items = list(world.read(path))
    assert not isinstance(items[0], Exception)
    assert "line 2:" in str(items[1]) and "more than an episode line may hold" in str(items[1])
    assert "line 3" in str(items[2]) and "instruction" in str(items[2]) and "2000" in str(items[2])


def test_a_broken_recording_is_skipped_and_the_ones_after_it_run(tmp_path):
    import shutil
    from pathlib import Path

    from adapters.replica.world import ReplicaWorld
    from film_pip.config import load_config
    from film_pip.planners import build_planner

    source = sorted((Path(__file__).resolve().parent / "data" / "recordings").glob("trial_*"))[:3]
    root = tmp_path / "recordings"
    for folder in source:
        shutil.copytree(folder, root / folder.name)
    cut = root / source[0].name / "true_map.npz"
    cut.write_bytes(cut.read_bytes()[:200])
    meta = json.loads((root / source[1].name / "episode.json").read_text())
    meta["instance_labels"] = {"one": "Apple"}
    (root / source[1].name / "episode.json").write_text(json.dumps(meta))
    cfg = load_config(Path(__file__).resolve().parents[1] / "configs" / "replay-fmm.yaml",
                      [f"world.recordings={root}", "world.gif=false"])
    logs: list[str] = []
    summary = ReplicaWorld(cfg.world).run(build_planner(cfg.planner), tmp_path / "out", progress=False,
                                          log=logs.append)
    assert summary["invalid_lines"] == 2 and len((tmp_path / "out" / "results.jsonl").read_text().splitlines()) == 1
    assert any("true_map.npz: unreadable" in m for m in logs)
    assert any("field 'instance_labels' must map instance ids to class names" in m for m in logs)


def test_overwrite_starts_again_and_resume_says_when_there_is_nothing_to_resume(tmp_path):
    from film_pip.config import load_config
    from film_pip.training import train
    from tests.conftest import tiny_config_dict

    raw = tiny_config_dict(tmp_path, **{"max_steps": 2, "checkpoint_every": 1})
    logs: list[str] = []
    train(load_config(raw=raw), resume=True, progress=False, log=logs.append)
    assert any("no checkpoint in" in m and "starting at step 0" in m for m in logs)
    raw["train"]["max_steps"] = 3
    logs.clear()
    train(load_config(raw=raw), overwrite=True, progress=False, log=logs.append)
    assert any(m.startswith("--overwrite: deleting the run") for m in logs)
    steps = [json.loads(line)["step"] for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert steps == [1, 2, 3]  # the old run's log went with it


def test_a_resumed_run_logs_each_step_once(tmp_path):
    from film_pip.config import load_config
    from film_pip.training import train
    from tests.conftest import tiny_config_dict

    raw = tiny_config_dict(tmp_path, **{"max_steps": 3, "checkpoint_every": 2})
    train(load_config(raw=raw), progress=False, log=lambda _: None)
    run = tmp_path / "run"
    (run / "latest").write_text("checkpoint-2")  # as if killed after step 3 was logged, before its save
    raw["train"]["max_steps"] = 4
    train(load_config(raw=raw), resume=True, progress=False, log=lambda _: None)
    steps = [json.loads(line)["step"] for line in (run / "log.jsonl").read_text().splitlines()]
    assert steps == [1, 2, 3, 4]


def test_the_learning_curve_leaves_the_trained_weights_as_they_are(tmp_path):
    """Evaluating the EMA weights every few steps draws nothing from the training's generators and puts the
    weights back: the same run with and without its learning curve ends in the same weights."""
    from safetensors.torch import load_file

    from film_pip.config import load_config
    from film_pip.training import train

    weights = []
    for name, every in (("curve", 2), ("plain", 0)):
        raw = tiny_config_dict_at(tmp_path / name, eval_every=every, eval_episodes=4)
        final = train(load_config(raw=raw), progress=False, log=lambda _: None)
        weights.append({k: v for f in sorted(final.rglob("*.safetensors")) for k, v in load_file(str(f)).items()})
    curve = [json.loads(line) for line in (tmp_path / "curve" / "run" / "log.jsonl").read_text().splitlines()]
    assert sum("eval" in r for r in curve) == 2  # steps 2 and 4
    assert weights[0].keys() == weights[1].keys() and all((weights[0][k] == weights[1][k]).all() for k in weights[0])


def tiny_config_dict_at(folder, **train):
    from tests.conftest import tiny_config_dict

    folder.mkdir(parents=True, exist_ok=True)
    return tiny_config_dict(folder, **train)
