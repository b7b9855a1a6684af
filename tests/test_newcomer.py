"""Issue-30 regressions a newcomer met: silent evaluation inside training, a detector option with a typo
taken silently, and summaries printed with sixteen digits."""

from __future__ import annotations

import json
import re

import pytest

from film_pip.config import ConfigError, load_config


def test_training_says_when_it_evaluates(tmp_path):
    from film_pip.training import train
    from tests.conftest import tiny_config_dict

    raw = tiny_config_dict(tmp_path, max_steps=2, eval_every=2, eval_episodes=3)
    logs: list[str] = []
    train(load_config(raw=raw), log=logs.append)
    assert any(re.match(r"step 2: evaluating .* on 3 held-out episodes", m) for m in logs), logs


@pytest.mark.parametrize("override", ["world.detector.labl=Apple", "world.depth.sigmaa=0.1"])
def test_a_typo_in_a_perception_module_option_is_an_error(override):
    with pytest.raises(ConfigError, match=override.split(".")[2].split("=")[0]):
        load_config("configs/replay-pip.yaml", [override, "world.detector.type=replay"]
                    if "detector" in override else [override, "world.depth.type=noisy"])


def test_summaries_are_printed_rounded(tmp_path):
    from click.testing import CliRunner

    from film_pip.cli import main

    runner = CliRunner()
    eps = tmp_path / "e.jsonl"
    eps.write_text(runner.invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", "3", "--size", "8"]).stdout)
    res = runner.invoke(main, ["eval", "configs/compile-mo1g.yaml", "world.size=[8,8]", "planner.type=fmm",
                               "--episodes", str(eps), "--output", str(tmp_path / "r.jsonl"), "--quiet"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout[res.stdout.index("{"):])
    assert summary["episodes"] == 3
    assert not re.search(r"\d\.\d{5,}", res.stdout), res.stdout
