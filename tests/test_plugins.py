"""The example plugin package (tests/plugin_example): installed with pip, found through the entry
points, and swapped in by config, each through the real registry and the real worlds."""

from __future__ import annotations

import importlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from film_pip import registry
from film_pip.config import ConfigError, load_config

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "tests" / "plugin_example"
RECORDING = ROOT / "tests" / "data" / "recordings" / "trial_T20190907_004321_405868-0-2"
REGISTRIES = (registry.planners, registry.detectors, registry.depth_sources, registry.worlds)


def _forget_entry_points() -> None:
    for reg in REGISTRIES:
        reg._entry_points = None
        reg._classes = {k: v for k, v in reg._classes.items() if not v.__module__.startswith("film_pip_example")}
    importlib.invalidate_caches()


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    """``pip install`` of the example package into a folder of its own, put on ``sys.path``."""
    target, source = tmp_path_factory.mktemp("site"), tmp_path_factory.mktemp("src") / "plugin"
    shutil.copytree(PLUGIN, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-deps",
                    "--no-build-isolation", "--no-index", "--target", str(target), str(source)], check=True)
    sys.path.insert(0, str(target))
    _forget_entry_points()
    yield target
    sys.path.remove(str(target))
    for name in [m for m in sys.modules if m.startswith("film_pip_example")]:
        del sys.modules[name]
    _forget_entry_points()


def test_each_plugin_is_registered_once_installed(plugin):
    assert (plugin / "film_pip_example-0.1.0.dist-info" / "entry_points.txt").is_file()
    for reg, name in zip(REGISTRIES, ("nearest_named", "colour_key", "median", "corridor")):
        assert name in reg.names(), (reg.group, reg.names())
        assert reg.get(name).__module__.startswith("film_pip_example.")


def test_the_plugin_world_keeps_the_contract_and_its_metric_can_fail(plugin, tmp_path):
    from film_pip.planners import build_planner
    from film_pip.world_checker import check_world

    cfg = load_config(raw={"world": {"type": "corridor", "size": [7, 9]}, "planner": {"type": "nearest_named"}})
    world = registry.worlds.get("corridor")(cfg.world)
    assert "generate" in check_world(world)
    episodes = tmp_path / "corridor.jsonl"
    episodes.write_text("".join(world.episode_line(e) + "\n" for e in world.generate(30, 5)))
    summary = world.evaluate(build_planner(cfg.planner), world.read(episodes), output=tmp_path / "r.jsonl",
                             progress=False)
    assert summary == {"episodes": 30, "success_rate": 100.0, "refused_moves": 0, "invalid_lines": 0}

    # the same planner told of another item walks to that one: every episode fails
    wrong = tmp_path / "wrong.jsonl"
    lines = [json.loads(line) for line in episodes.read_text().splitlines()]
    for line in lines:
        line["instruction"] = "find the " + next(i for i in line["items"] if i != line["target"])
    wrong.write_text("".join(json.dumps(line) + "\n" for line in lines))
    summary = world.evaluate(build_planner(cfg.planner), world.read(wrong), output=tmp_path / "w.jsonl",
                             progress=False)
    assert summary["success_rate"] == 0.0


def test_the_plugin_planner_swaps_into_compile_by_config(plugin, tmp_path):
    from film_pip.planners import build_planner

    cfg = load_config(ROOT / "configs" / "compile-mo1g.yaml", ["planner.type=nearest_named"])
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    planner = build_planner(cfg.planner)
    assert type(planner).__name__ == "NearestNamedPlanner"
    summary = world.evaluate(planner, world.generate(20, 3), output=tmp_path / "r.jsonl", progress=False)
    assert summary["episodes"] == 20 and summary["executed_sr"] > 50.0, summary


def test_the_plugin_detector_and_depth_swap_into_the_replay_pipeline(plugin, tmp_path):
    from adapters.replica.palette import replica_colour
    from film_pip.planners import build_planner

    target = json.loads((RECORDING / "episode.json").read_text())["target"]["type"]

    def replay(colour) -> dict:
        cfg = load_config(ROOT / "configs" / "replay-fmm.yaml", [
            f"world.recordings={RECORDING}", "world.gif=false", "world.detector.type=colour_key",
            f"world.detector.colours={json.dumps({target: colour})}", "world.depth.type=median"])
        world = registry.worlds.get(cfg.world.type)(cfg.world)
        detector, depth = world.modules()
        assert (type(detector).__name__, type(depth).__name__) == ("ColourKeyDetector", "MedianDepth")
        out = tmp_path / str(colour)
        world.run(build_planner(cfg.planner), out, progress=False, log=lambda _: None)
        return json.loads((out / "results.jsonl").read_text())

    seen = replay(replica_colour(target))
    assert seen["target_recalled"] and seen["action_agreement"] > 0.5
    assert not replay((0.1, 0.1, 0.9))["target_recalled"]  # keyed to another colour, it never finds it
    with pytest.raises(ConfigError, match="tolerance"):
        load_config(ROOT / "configs" / "replay-fmm.yaml", ["world.detector.type=colour_key",
                                                           "world.detector.tolerance=-1"])
