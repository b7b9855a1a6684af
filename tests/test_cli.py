"""End-to-end CLI smoke test on a tiny model: episodes -> train -> resume -> eval -> plan -> viz."""

import json
from pathlib import Path

import pytest
import torch

import yaml
from click.testing import CliRunner

from film_pip.cli import main
from film_pip.planners.pip import BUILTIN_DIR
from tests.conftest import tiny_config_dict


def test_cli_end_to_end(tmp_path):
    runner = CliRunner()
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(tiny_config_dict(tmp_path)))

    res = runner.invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", "5", "--seed", "3", "--size", "8"])
    assert res.exit_code == 0, res.output
    eps = tmp_path / "eps.jsonl"
    lines = res.output.strip().splitlines()
    assert len(lines) == 5
    eps.write_text("\n".join(lines[:2] + ['{"format": 1, "id": "broken"', lines[2]]) + "\n")

    res = runner.invoke(main, ["train", str(cfg), "train.max_steps=2"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(main, ["train", str(cfg)])  # without --resume: refused, the run is kept
    assert res.exit_code == 1 and "already holds a run (checkpoint-2, final): pass --resume" in res.output
    assert "Traceback" not in res.output and (tmp_path / "run" / "checkpoint-2").is_dir()
    res = runner.invoke(main, ["train", str(cfg), "--resume"])  # continues 2 -> 4
    assert res.exit_code == 0, res.output
    assert "resumed from" in res.output
    log = [json.loads(l) for l in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log if "step" in r] == [1, 2, 3, 4]
    assert (tmp_path / "run" / "final" / "planner_config.json").is_file()

    out = tmp_path / "res.jsonl"
    res = runner.invoke(main, ["eval", str(cfg), "--episodes", str(eps), "--output", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    assert "line 3" in res.output  # the broken line is reported, the rest runs
    results = [json.loads(l) for l in out.read_text().splitlines()]
    assert len(results) == 3
    assert set(results[0]) == {"id", "success", "trajectory", "steps", "collisions", "refused_moves", "replans",
                               "denoiser_calls", "planning_seconds"}
    assert all(r["collisions"] == 0 for r in results)
    summary = json.loads((tmp_path / "res.summary.json").read_text())
    assert summary["episodes"] == 3 and summary["invalid_lines"] == 1

    res = runner.invoke(main, ["eval", str(cfg), "--episodes", str(eps), "--output", str(out), "--quiet"])
    assert "resuming: 3 episodes already" in res.output
    assert len(out.read_text().splitlines()) == 3  # nothing ran twice

    res = runner.invoke(main, ["eval", str(cfg), "planner.type=oracle", "--episodes", str(eps),
                               "--output", str(tmp_path / "oracle.jsonl"), "--quiet"])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "oracle.summary.json").read_text())["executed_sr"] == 100.0

    res = runner.invoke(main, ["plan", str(cfg), "--episodes", str(eps), "--out", str(tmp_path / "p.png")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "p.png").stat().st_size > 1000

    res = runner.invoke(main, ["viz", str(out), "--episodes", str(eps), "--out", str(tmp_path / "viz"), "--gif",
                               "--limit", "2"])
    assert res.exit_code == 0, res.output
    assert len(list((tmp_path / "viz").glob("*.png"))) == 2
    assert len(list((tmp_path / "viz").glob("*.gif"))) == 2


def test_cli_config_error_is_one_line(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(tiny_config_dict(tmp_path)))
    res = CliRunner().invoke(main, ["train", str(cfg), "train.max_stepz=2"])
    assert res.exit_code != 0
    assert "train.max_stepz: unknown key" in res.output


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(tiny_config_dict(tmp_path)))
    eps = tmp_path / "e.jsonl"
    eps.write_text(CliRunner().invoke(main, ["episodes", "compile", "--n", "1", "--size", "8"]).output)
    res = CliRunner().invoke(main, ["eval", str(cfg), "--episodes", str(eps), "--output", str(tmp_path / "o.jsonl")])
    assert res.exit_code != 0 and "no PIP checkpoint" in res.output
    shipped = sorted(d.parent.name for d in BUILTIN_DIR.glob("*/planner_config.json"))
    assert {"kuka-onehot", "kuka-language"} <= set(shipped)
    assert ", ".join(f"builtin:{n}" for n in shipped) in res.output  # every shipped checkpoint is named


def test_stages_train_on_their_own_data_first_and_bad_stage_keys_are_config_errors(tmp_path):
    from film_pip.config import ConfigError, load_config
    from film_pip.training import train

    raw = tiny_config_dict(tmp_path, **{"max_steps": 4, "stages": [
        {"steps": 2, "world": {"size": [6, 6]}, "data": {"episodes": 10}}]})
    logs: list[str] = []
    with pytest.raises(ValueError, match=r"train.stages\[0\]: its maps have another label vocabulary or size"):
        train(load_config(raw=raw), progress=False, log=logs.append)
    raw["train"]["stages"][0]["world"] = {"setting": "p-mo2g"}
    raw["train"]["output_dir"] = str(tmp_path / "staged")
    final = train(load_config(raw=raw), progress=False, log=logs.append)
    assert "stage 0: 2 steps" in " ".join(logs) and "10 states" not in " ".join(logs)
    staged = json.loads((tmp_path / "staged" / "dataset-stage-0" / "key.json").read_text())
    assert staged["world"]["setting"] == "p-mo2g" and staged["data"]["episodes"] == 10
    assert json.loads((final / "planner_config.json").read_text())["training"]["stages"] == [2]
    for bad, field in [({"world": {"sizee": [6, 6]}}, "sizee"), ({"data": {"episodes": 0}}, "episodes"),
                       ({"steps": 9}, "max_steps")]:
        raw["train"]["stages"] = [{"steps": 2, **bad}]
        with pytest.raises(ConfigError, match=field):
            load_config(raw=raw)


def test_init_from_copies_weights_and_rejects_other_architectures(tmp_path):
    from film_pip.config import load_config
    from film_pip.models.pipeline_pip import PIPPipeline
    from film_pip.training import train

    source = train(load_config(raw=tiny_config_dict(tmp_path / "a", **{"max_steps": 1})), progress=False,
                   log=lambda _: None)
    cfg = tiny_config_dict(tmp_path / "b", **{"max_steps": 1, "learning_rate": 1e-12, "init_from": str(source)})
    tuned = train(load_config(raw=cfg), progress=False, log=lambda _: None)
    a, b = PIPPipeline.from_pretrained(source).unet, PIPPipeline.from_pretrained(tuned).unet
    for (name, x), y in zip(a.state_dict().items(), b.state_dict().values()):
        assert torch.allclose(x.float(), y.float(), atol=1e-3), name  # one step at lr 1e-12 moves nothing

    wider = tiny_config_dict(tmp_path / "c", **{"max_steps": 1, "init_from": str(source)})
    wider["model"]["block_out_channels"] = [16, 16]
    with pytest.raises(ValueError, match="another architecture"):
        train(load_config(raw=wider), progress=False, log=lambda _: None)


def test_plan_works_on_kuka_and_other_commands_say_what_a_world_offers(tmp_path):
    """``plan`` through the Kuka world (the expert's first move, painted and drawn), and a command that a
    world does not offer answers in one line with what it does offer."""
    runner = CliRunner()
    config = str(Path(__file__).resolve().parents[1] / "configs" / "kuka-stack.yaml")
    eps = tmp_path / "k.jsonl"
    eps.write_text(runner.invoke(main, ["episodes", "kuka", "--task", "stack", "--mode", "single", "--n", "1"]).output)
    res = runner.invoke(main, ["plan", config, "planner.type=expert", "--episodes", str(eps),
                               "--out", str(tmp_path / "k.png")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    first = json.loads(eps.read_text().splitlines()[0])
    top, bottom = first["constraints"][0]
    assert out["pick"] == top and (tmp_path / "k.png").stat().st_size > 1000
    res = runner.invoke(main, ["viz", str(eps), "--episodes", str(eps), "--world", "kuka"])
    assert res.exit_code != 0
    assert res.output.strip().splitlines()[-1] == (
        "Error: world 'kuka' does not support film-pip viz (it offers: generate, pick_place_rollouts, plan, quick_eval, "
        "training_set)")
    res = runner.invoke(main, ["run", config, "planner.type=expert"])
    assert res.exit_code != 0 and "world 'kuka' does not support film-pip run" in res.output
    # another world's episode file: every line is skipped, and that is an error, not an empty success
    mo1g = tmp_path / "mo1g.jsonl"
    mo1g.write_text(runner.invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", "3"]).output)
    res = runner.invoke(main, ["eval", config, "planner.type=expert", "--episodes", str(mo1g),
                               "--output", str(tmp_path / "r.jsonl"), "--quiet"])
    assert res.exit_code == 1 and "none of its 3 episode lines is a kuka episode" in res.output
    res = runner.invoke(main, ["eval", config, "planner.type=expert", "--episodes", str(eps),
                               "--output", str(tmp_path / "ok.jsonl"), "--quiet"])
    assert res.exit_code == 0 and '"episodes": 1' in res.output


def test_version():
    res = CliRunner().invoke(main, ["--version"])
    assert res.exit_code == 0 and res.output.startswith("film-pip, version ")


def test_missing_world_data_is_one_line_saying_how_to_point_at_it(tmp_path):
    config = str(Path(__file__).resolve().parents[1] / "configs" / "alfred-nav-fmm.yaml")
    eps = tmp_path / "e.jsonl"
    eps.write_text("\n")
    res = CliRunner().invoke(main, ["eval", config, f"world.alfred_root={tmp_path / 'nowhere'}", "--episodes",
                                    str(eps), "--output", str(tmp_path / "r.jsonl")])
    assert res.exit_code == 1 and "Traceback" not in res.output
    last = res.output.strip().splitlines()[-1]
    assert last.startswith("Error: ") and "no ALFRED data here" in last and "world.alfred_root=DIR" in last


@pytest.mark.parametrize("setting", ["mo1g", "p-mo2g"])
def test_demo_runs_from_anywhere_on_the_checkpoints_own_settings(tmp_path, monkeypatch, setting):
    """No config file is read: the shipped checkpoint keeps how its config ran it (planner_config.json
    'run'), so the demo works from a wheel, in a folder with no checkout beside it."""
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(main, ["demo", "compile", "--setting", setting, "--n", "3", "--out", "show"])
    assert res.exit_code == 0, res.output
    assert res.output.count(" -> show/") == 3 and len(list((tmp_path / "show").glob("*.png"))) == 3
    summary = json.loads(res.output[res.output.index("{"):])
    assert summary["episodes"] == 3 and summary["executed_sr"] >= 66.0
    info = json.loads((BUILTIN_DIR / f"compile-{setting}" / "planner_config.json").read_text())
    assert info["run"]["planner"]["type"] == "pip" and "checkpoint" not in info["run"]["planner"]


def test_eval_seed_seeds_the_planner_and_is_refused_where_nothing_is_drawn():
    import click
    import torch

    from film_pip.cli import _planner
    from film_pip.config import load_config

    seeded = _planner(load_config("configs/compile-mo1g.yaml", ["eval.seed=7"]))
    own = _planner(load_config("configs/compile-mo1g.yaml", ["planner.seed=3"]))
    assert seeded.config.seed == 7 and own.config.seed == 3
    draws = []
    for planner in (seeded, own, _planner(load_config("configs/compile-mo1g.yaml", ["planner.seed=7"]))):
        planner.reset()
        draws.append(torch.randn(4, generator=planner.generator))
    assert not torch.equal(draws[0], draws[1]) and torch.equal(draws[0], draws[2])
    with pytest.raises(click.ClickException, match="draws nothing at random"):
        _planner(load_config("configs/compile-mo1g.yaml", ["planner.type=expert", "eval.seed=7"]))


def test_limits_are_config_fields_and_a_line_past_one_is_skipped_with_its_field(tmp_path):
    """A 600 x 600 CompILE grid and a 2001-character instruction pass the default limits by one line each;
    the other episodes run. Raised in the config, the same lines are read."""
    from adapters.compile.episodes import parse_episode
    from film_pip import episode_files

    runner = CliRunner()
    res = runner.invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", "1", "--seed", "3", "--size", "8"])
    good = json.loads(res.output.strip().splitlines()[0])
    big = {**good, "id": "big", "size": [600, 600]}
    wordy = {**good, "id": "wordy", "instruction": "go " * 667}
    episodes = tmp_path / "ep.jsonl"
    episodes.write_text("\n".join(json.dumps(e) for e in (good, big, wordy)) + "\n")
    try:
        res = runner.invoke(main, ["eval", "configs/compile-mo1g.yaml", "planner.type=fmm", "--episodes",
                                   str(episodes), "--output", str(tmp_path / "r.jsonl"), "--quiet"])
        assert res.exit_code == 0, res.output
        assert "line 2 (big): field 'size': 600 x 600 is 360000 cells" in res.output
        assert "line 3 (wordy): field 'instruction': 2001 characters" in res.output
        assert len((tmp_path / "r.jsonl").read_text().splitlines()) == 1
        res = runner.invoke(main, ["eval", "configs/compile-mo1g.yaml", "planner.type=fmm",
                                   "limits.grid_cells=400000", "limits.instruction_chars=3000", "--episodes",
                                   str(episodes), "--output", str(tmp_path / "r2.jsonl"), "--quiet"])
        assert res.exit_code == 0 and "skipped" not in res.output, res.output
        assert len((tmp_path / "r2.jsonl").read_text().splitlines()) == 3
        assert parse_episode(json.dumps(big)).size == (600, 600)
        assert parse_episode(json.dumps(wordy)).id == "wordy"
    finally:
        episode_files.set_limits(**episode_files.Limits().__dict__)
    with pytest.raises(episode_files.EpisodeError, match="limits.grid_cells"):
        parse_episode(json.dumps(big))
