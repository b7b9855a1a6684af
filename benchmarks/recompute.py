"""Every figure of ``benchmarks/results/*.json`` again, from its shipped per-episode files; nothing is rerun.

    python benchmarks/recompute.py                 # every table, beside its stored figures
    python benchmarks/recompute.py table2-mo1g     # the tables whose file name holds one of these words
    python benchmarks/recompute.py --strict        # exit 1 if a figure differs or has no per-episode file

A stored figure names its per-episode file by the ``--output`` of its command; the file lives in
``benchmarks/results/runs/``, beside its ``.metrics.jsonl``. The world's own summary recomputes the figure
(CompILE, ALFRED and the replica's closed loop, Kuka), so a figure that recomputes here is the one
``film-pip eval`` would print for those files.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
RUNS = RESULTS / "runs"


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.is_file() else []


def _compile(results: Path, metrics: Path) -> dict:
    from adapters.compile.evaluate import summarize

    return summarize(_lines(results), _lines(metrics))


def _alfred(results: Path, metrics: Path) -> dict:
    from adapters.alfred.summary import summarize

    return summarize(results, metrics)


def _kuka(results: Path, metrics: Path) -> dict:
    from adapters.kuka.world import summarize

    return summarize(results, metrics)


# which world's summary made a stored figure, told by its headline field; the fields compared
SUMMARIES: list[tuple[str, Callable[[Path, Path], dict], tuple[str, ...]]] = [
    ("executed_sr", _compile, ("executed_sr", "coverage_sr", "path_f1", "collisions", "refused_moves")),
    ("satisfied_pct", _kuka, ("satisfied_pct", "episodes_all_satisfied_pct")),
    ("plw_sr", _alfred, ("sr", "plw_sr", "task_sr", "gc", "plw_gc", "collisions")),
]


def figures(data, where: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], dict]]:
    """Every stored figure in a results file: a mapping whose ``film-pip`` command names its output."""
    if isinstance(data, dict):
        command = data.get("command")
        if isinstance(command, str) and command.startswith("film-pip ") and "--output " in command:
            yield where, data
        for key, value in data.items():
            if key != "command":
                yield from figures(value, (*where, str(key)))


def output_of(command: str) -> Path:
    return RUNS / command.rsplit("--output ", 1)[1].split()[0]


def check(stored: dict) -> tuple[str, float | None, str]:
    """(status, largest difference, detail): status is ``same``, ``differs``, ``no file`` or ``unknown``."""
    kind = next(((fn, fields) for key, fn, fields in SUMMARIES if key in stored), None)
    if kind is None:
        return "unknown", None, "no recomputable field"
    fn, fields = kind
    results = output_of(stored["command"])
    if not results.is_file():
        return "no file", None, str(results.relative_to(ROOT))
    again = fn(results, results.with_name(results.name.removesuffix(".jsonl") + ".metrics.jsonl"))
    worst, parts = 0.0, []
    for field in fields:
        if field not in stored:
            continue
        diff = abs(float(again.get(field, float("nan"))) - float(stored[field]))
        worst = max(worst, diff) if diff == diff else float("inf")
        parts.append(f"{field} {again.get(field, float('nan')):.2f}")
    if again.get("episodes") != stored.get("episodes", again.get("episodes")):
        worst = float("inf")
        parts.append(f"episodes {again.get('episodes')} (stored {stored.get('episodes')})")
    return ("same" if worst < 1e-6 else "differs"), worst, ", ".join(parts)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tables", nargs="*", help="only the results files whose name holds one of these words")
    p.add_argument("--strict", action="store_true", help="exit 1 unless every figure recomputes equal")
    args = p.parse_args(argv)
    counts = {"same": 0, "differs": 0, "no file": 0, "unknown": 0}
    for name in sorted(RESULTS.glob("*.json")):
        if args.tables and not any(word in name.stem for word in args.tables):
            continue
        data = json.loads(name.read_text())
        for where, stored in figures(data):
            status, worst, detail = check(stored)
            counts[status] += 1
            label = " / ".join(w for w in where if w not in ("rows", "cells", "settings")) or "(the file)"
            gap = "" if worst is None else f" (largest difference {worst:.4f})"
            print(f"{name.name}: {label}: {status}{gap}: {detail}")
    print(", ".join(f"{n} {status}" for status, n in counts.items()))
    return 1 if args.strict and (counts["differs"] or counts["no file"]) else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
