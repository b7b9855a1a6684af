"""``benchmarks/recompute.py``: a shipped figure recomputes from its per-episode files, and a figure that
does not match them, or has none, is reported as such."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def recompute():
    spec = importlib.util.spec_from_file_location("recompute", ROOT / "benchmarks" / "recompute.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(table: str, row: str) -> dict:
    return json.loads((ROOT / "benchmarks" / "results" / f"{table}.json").read_text())["rows"][row]


def test_a_shipped_compile_figure_recomputes(recompute):
    stored = _row("table2-mo1g", "BC (strong)")
    status, worst, detail = recompute.check(stored)
    assert status == "same", detail
    assert worst < 1e-6


@pytest.mark.parametrize("field, delta", [("executed_sr", 0.1), ("path_f1", -0.5), ("refused_moves", 1)])
def test_a_figure_that_the_files_do_not_give_differs(recompute, field, delta):
    stored = dict(_row("table2-mo1g", "BC (strong)"))
    stored[field] += delta
    status, worst, _ = recompute.check(stored)
    assert status == "differs"
    assert worst == pytest.approx(abs(delta))


def test_an_episode_count_that_the_files_do_not_hold_differs(recompute):
    stored = dict(_row("table2-mo1g", "BC (strong)"), episodes=999)
    assert recompute.check(stored)[0] == "differs"


def test_a_figure_without_its_file_is_named(recompute, tmp_path):
    stored = dict(_row("table2-mo1g", "BC (strong)"))
    stored["command"] = stored["command"].replace("--output mo1g-bc-strong.jsonl", "--output nowhere.jsonl")
    status, _, detail = recompute.check(stored)
    assert status == "no file"
    assert detail.endswith("nowhere.jsonl")


def test_the_alfred_and_kuka_summaries_are_used_for_their_tables(recompute):
    film = json.loads((ROOT / "benchmarks" / "results" / "table1-alfred-t60.json").read_text())
    stored = film["settings"]["valid_unseen, partial"]["FILM (FMM, exact)"]
    assert recompute.check(stored)[0] == "same"
    assert recompute.check(dict(stored, plw_sr=stored["plw_sr"] + 1))[0] == "differs"
    kuka = json.loads((ROOT / "benchmarks" / "results" / "table3-kuka.json").read_text())
    cell = kuka["cells"]["PIP w/ SI"]["multi rearrange"]
    assert recompute.check(cell)[0] == "same"
    assert recompute.check(dict(cell, satisfied_pct=100.0))[0] == "differs"


def test_only_film_pip_commands_count_as_figures(recompute):
    data = {"command": "python benchmarks/x.py --output benchmarks/results/x.json",
            "rows": {"a": {"command": "film-pip eval c.yaml --episodes e.jsonl --output a.jsonl"}}}
    assert [where for where, _ in recompute.figures(data)] == [("rows", "a")]
