"""The same evaluation twice gives the same result files, timing fields aside, in every world, with the
shipped PIP planners (whose sampler draws noise); the seed decides what is drawn."""

from __future__ import annotations

import json

import pytest

from film_pip import registry
from film_pip.config import load_config
from film_pip.episode_files import untimed
from film_pip.planners import build_planner


def _untimed(line: str) -> dict:
    return untimed(json.loads(line))


def _evaluate(config: str, overrides: list[str], n: int, out) -> list[dict]:
    cfg = load_config(config, overrides)
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    episodes = list(world.example_episodes(n))
    world.evaluate(build_planner(cfg.planner), episodes, cfg.onthefly, batch_size=cfg.eval.batch_size,
                   output=out, progress=False)
    lines = [_untimed(line) for line in out.read_text().splitlines()]
    assert len(lines) == n
    metrics = out.with_name(out.stem + ".metrics.jsonl")
    return lines + ([_untimed(line) for line in metrics.read_text().splitlines()] if metrics.is_file() else [])


@pytest.mark.parametrize("config,overrides,n", [
    ("configs/compile-mo1g.yaml", [], 6),
    ("configs/kuka-stack.yaml", ["world.mode=single"], 2),
    ("configs/alfred-nav-pip.yaml", [], 3),
], ids=["compile", "kuka", "alfred"])
def test_the_same_eval_twice_gives_the_same_files_timing_aside(tmp_path, config, overrides, n):
    first = _evaluate(config, overrides, n, tmp_path / "a.jsonl")
    assert _evaluate(config, overrides, n, tmp_path / "b.jsonl") == first


def test_the_seed_decides_the_painted_plan():
    """Two planners of one seed paint the same raw plan; eval.seed gives the planner another seed, and
    then another plan (the noise it starts from differs)."""
    import numpy as np

    from adapters.kuka.episodes import generate_episode
    from adapters.kuka.task import KukaTask
    from adapters.kuka.world import KukaWorld
    from film_pip.cli import _planner

    raws = []
    for overrides in ([], [], ["eval.seed=5"]):
        cfg = load_config("configs/kuka-stack.yaml", ["world.mode=single", *overrides])
        world = KukaWorld(cfg.world)
        task = KukaTask(generate_episode("stack", "single", 0, 3), world.scene, cfg.world.expert_order)
        planner = _planner(cfg)
        planner.reset()
        raws.append(planner.plan_batch([world.request(task)])[0].raw)
    assert np.array_equal(raws[0], raws[1]) and not np.allclose(raws[0], raws[2])
