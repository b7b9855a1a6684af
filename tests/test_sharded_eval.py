"""``film-pip eval --workers N`` / ``--ray``: the same result file as one process, timing aside, and a
resumed sharded run that neither repeats nor misses an episode."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from film_pip.cli import main
from film_pip.episode_files import untimed
from film_pip.sharded_eval import chunks

CONFIG = "configs/compile-mo1g.yaml"


def _episodes(tmp_path, n: int, name: str = "e.jsonl"):
    path = tmp_path / name
    res = CliRunner().invoke(main, ["episodes", "compile", "--setting", "mo1g", "--n", str(n), "--seed", "77"])
    assert res.exit_code == 0, res.output
    path.write_text(res.output)
    return path


def _eval(eps, out, *extra):
    res = CliRunner().invoke(main, ["eval", CONFIG, "eval.batch_size=8", *extra, "--episodes", str(eps),
                                    "--output", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    lines = [untimed(json.loads(line)) for line in out.read_text().splitlines()]
    side = out.with_name(out.stem + ".metrics.jsonl")
    return lines, [untimed(json.loads(line)) for line in side.read_text().splitlines()]


def test_chunks_keep_order_and_batch_size():
    ids = [f"e{i}" for i in range(20)]
    assert chunks(ids, 8) == [ids[:8], ids[8:16], ids[16:]]
    assert sum(chunks(ids, 8), []) == ids and chunks([], 8) == []


def test_two_workers_write_what_one_process_writes(tmp_path):
    """PIP draws a batch's noise together; the chunks are the batches one process forms, so even its
    plans are the same, line for line and in the same order."""
    eps = _episodes(tmp_path, 20)
    one = _eval(eps, tmp_path / "one.jsonl")
    two = _eval(eps, tmp_path / "two.jsonl", "--workers", "2")
    assert len(one[0]) == 20 and two == one
    summary = json.loads((tmp_path / "two.summary.json").read_text())
    assert summary["episodes"] == 20
    assert untimed(summary) == untimed(json.loads((tmp_path / "one.summary.json").read_text()))


def test_a_killed_sharded_run_is_repaired_and_finished(tmp_path):
    """Cut as a kill leaves it (a half line, metrics lines past the last whole result), then rerun with
    two workers: every id once, and the lines of a clean run."""
    eps = _episodes(tmp_path, 20)
    clean = _eval(eps, tmp_path / "clean.jsonl", "planner.type=fmm")
    out = tmp_path / "killed.jsonl"
    _eval(eps, out, "planner.type=fmm", "--workers", "2")
    rows = out.read_text().splitlines()
    side = out.with_name(out.stem + ".metrics.jsonl")
    out.write_text("\n".join(rows[:9]) + "\n" + rows[9][:15])  # 9 whole lines, then one cut by the kill
    side.write_text("\n".join(side.read_text().splitlines()[:12]) + "\n")  # three metrics lines beyond
    again = _eval(eps, out, "planner.type=fmm", "--workers", "2")
    ids = [r["id"] for r in again[0]]
    assert len(ids) == len(set(ids)) == 20 and again == clean  # FMM draws nothing: the clean run's lines


def test_ray_runs_the_same_chunks(tmp_path):
    pytest.importorskip("ray", reason="the ray extra is not installed (pip install -e \".[ray]\")")
    eps = _episodes(tmp_path, 12)
    one = _eval(eps, tmp_path / "one.jsonl", "planner.type=fmm")
    assert _eval(eps, tmp_path / "ray.jsonl", "planner.type=fmm", "--workers", "2", "--ray", "local") == one


def test_workers_must_be_positive(tmp_path):
    eps = _episodes(tmp_path, 2)
    res = CliRunner().invoke(main, ["eval", CONFIG, "--episodes", str(eps), "--output", str(tmp_path / "o.jsonl"),
                                    "--workers", "0"])
    assert res.exit_code != 0 and "--workers" in res.output
