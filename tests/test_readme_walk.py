"""The README, walked as a newcomer would: every command it names, on every world it names, with small
n, from a folder outside the checkout (configs are found by the shipped-path rule). Each exits 0; each
user error in the walk is one line, never a traceback."""

from __future__ import annotations

import shlex

import pytest
from click.testing import CliRunner

from film_pip.cli import main

SETUP = [
    "episodes compile --setting mo1g --n 3 --seed 100 --size 8 > mo1g.jsonl",
    "episodes alfred --split valid_unseen > vu-all.jsonl",
    "episodes kuka --task stack --mode multi --n 1 --seed 500 > ks.jsonl",
]
SMALL_COMPILE = "world.size=[8,8]"
WALK = {
    "compile": [
        f"eval configs/compile-mo1g.yaml {SMALL_COMPILE} --episodes mo1g.jsonl --output res.jsonl --quiet",
        f"eval configs/compile-mo1g.yaml {SMALL_COMPILE} planner.type=fmm --episodes mo1g.jsonl --output fmm.jsonl",
        f"plan configs/compile-mo1g.yaml {SMALL_COMPILE} --episodes mo1g.jsonl --index 1 --out plan.png",
        "viz res.jsonl --episodes mo1g.jsonl --out viz/",
        "train configs/compile-mo1g.yaml data.episodes=16 train.max_steps=2 train.batch_size=4 "
        "train.checkpoint_every=1 train.eval_every=2 train.eval_episodes=2 train.output_dir=run",
        "train configs/compile-mo1g.yaml data.episodes=16 train.max_steps=3 train.batch_size=4 "
        "train.checkpoint_every=1 train.eval_every=3 train.eval_episodes=2 train.output_dir=run --resume",
        "demo --n 2 --out demo",
    ],
    "alfred": [
        "eval configs/alfred-nav-fmm.yaml --episodes vu.jsonl --output afmm.jsonl --quiet",
        "eval configs/alfred-nav-fmm.yaml planner.type=expert --episodes vu.jsonl --output expert.jsonl --quiet",
        "eval configs/alfred-nav-pip.yaml --episodes vu.jsonl --output pip.jsonl --quiet",
    ],
    "kuka": [
        "eval configs/kuka-stack.yaml planner.type=expert --episodes ks.jsonl --output kexpert.jsonl --quiet",
        "plan configs/kuka-stack.yaml --episodes ks.jsonl --out kplan.png",
    ],
    "replica": [
        "run configs/replay-pip.yaml world.gif=false --limit 1 --output runs/replay --quiet",
        "run configs/replay-fmm.yaml world.depth.type=noisy world.depth.sigma=0.05 world.gif=false --limit 1 "
        "--output runs/noisy --quiet",
        "record --split valid_unseen --n 1 --max-actions 12 --seed 0 --out recs/",
        "run configs/replay-fmm.yaml world.recordings=recs/ world.gif=false --output runs/recs --quiet",
    ],
}
USER_ERRORS = [
    ("eval configs/alfred-nav-fmm.yaml world.alfred_root=nowhere --episodes vu.jsonl --output x.jsonl",
     "world.alfred_root=DIR"),
    ("eval configs/kuka-stack.yaml --episodes mo1g.jsonl --output y.jsonl", "mo1g.jsonl"),
    ("eval configs/compile-mo1g.yaml planner.stepz=3 --episodes mo1g.jsonl --output z.jsonl", "stepz"),
    ("plan configs/alfred-nav-pip.yaml --episodes vu.jsonl --out aplan.png", "'alfred_nav' does not support"),
]


def _invoke(line: str):
    args = shlex.split(line)
    into = None
    if ">" in args:
        into = args[args.index(">") + 1]
        args = args[: args.index(">")]
    res = CliRunner().invoke(main, args)
    if into and res.exit_code == 0:
        with open(into, "w") as f:
            f.write(res.stdout)
    return res


@pytest.fixture(scope="module")
def walk_dir(tmp_path_factory):
    import os

    folder = tmp_path_factory.mktemp("newcomer")
    before = os.getcwd()
    os.chdir(folder)
    try:
        for line in SETUP:
            res = _invoke(line)
            assert res.exit_code == 0, f"{line}\n{res.output}"
        with open("vu-all.jsonl") as f, open("vu.jsonl", "w") as g:
            g.write("".join(f.readlines()[:1]))
        yield folder
    finally:
        os.chdir(before)


@pytest.mark.parametrize("world", sorted(WALK))
def test_every_readme_command_exits_0(walk_dir, world, monkeypatch):
    monkeypatch.chdir(walk_dir)
    for line in WALK[world]:
        res = _invoke(line)
        assert res.exit_code == 0 and res.exception is None, f"film-pip {line}\n{res.output}"


@pytest.mark.parametrize("line,names", USER_ERRORS, ids=["missing data root", "another world's file", "wrong key", "a capability the world lacks"])
def test_user_errors_in_the_walk_are_one_line(walk_dir, line, names, monkeypatch):
    monkeypatch.chdir(walk_dir)
    res = _invoke(line)
    assert res.exit_code != 0 and "Traceback" not in res.output
    errors = [m for m in res.output.splitlines() if m.startswith("Error")]
    assert len(errors) == 1 and names in errors[0], res.output
