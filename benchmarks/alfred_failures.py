"""Why ALFRED navigation episodes fail, from the shipped per-episode result files (no rerun).

Each failed episode falls in one class:
- "stopped within 1.5 m, facing away": the stop was near enough but not facing the target's quadrant;
- "stopped farther than 1.5 m";
- "step limit": the episode never stopped.
It also counts runs of refused moves in a row at one pose (MoveAhead into a blocked cell, again and again).

    python benchmarks/alfred_failures.py benchmarks/results/runs/alfred-valid_unseen-t60-full-film.jsonl ...
    python benchmarks/alfred_failures.py --json OUT.json FILES...
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

from adapters.alfred.task import SUCCESS_RADIUS_M


def read_result_lines(path: Path) -> list[dict]:
    """The whole JSON lines of a result file, one per id as the world's summary counts them (the last); a cut
    or broken line is named and skipped."""
    rows = {}
    for lineno, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            rows[row["id"]] = row
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            print(f"{path}:{lineno}: skipped, not a whole result line ({err})")
    return list(rows.values())


def failure_class(result: dict, metrics: dict) -> str | None:
    """None for a success, else the failure's class (see the module's docstring)."""
    if result.get("success"):
        return None
    if not result.get("actions") or result["actions"][-1] != "Stop":
        return "step limit"
    if metrics.get("final_distance_m", float("inf")) <= SUCCESS_RADIUS_M:
        return "stopped within 1.5 m, facing away"
    return "stopped farther than 1.5 m"


def refused_runs(result: dict) -> list[int]:
    """Lengths of the runs of MoveAheads in a row that left the pose unchanged (turns end a run)."""
    runs, run = [], 0
    poses = result.get("poses", [])
    for i, action in enumerate(result.get("actions", [])):
        if action == "MoveAhead" and i + 1 < len(poses) and poses[i] == poses[i + 1]:
            run += 1
            continue
        if action in ("MoveAhead", "RotateLeft", "RotateRight", "Stop") and run:
            runs.append(run)
            run = 0
    return runs + ([run] if run else [])


def breakdown(results: Path) -> dict:
    """Counts for one result file and its ``.metrics.jsonl`` beside it."""
    rows = read_result_lines(results)
    metrics_path = results.with_name(results.name.removesuffix(".jsonl") + ".metrics.jsonl")
    metrics = {m["id"]: m for m in read_result_lines(metrics_path)} if metrics_path.exists() else {}
    classes = collections.Counter()
    runs = collections.Counter()
    for r in rows:
        kind = failure_class(r, metrics.get(r["id"], {}))
        if kind:
            classes[kind] += 1
        runs.update(refused_runs(r))
    n = len(rows)
    near = classes["stopped within 1.5 m, facing away"]
    return {"file": str(results), "episodes": n, "successes": n - sum(classes.values()),
            "failures": dict(classes.most_common()),
            "sr_if_facing_were_not_required": round(100.0 * (n - sum(classes.values()) + near) / max(n, 1), 1),
            "refused_moves": sum(k * v for k, v in runs.items()),
            "refused_runs": {str(k): v for k, v in sorted(runs.items())},
            "refused_in_runs_of_10_or_more": sum(k * v for k, v in runs.items() if k >= 10)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", type=Path, help="result files (*.jsonl, not *.metrics.jsonl)")
    ap.add_argument("--json", type=Path, help="also write the breakdowns there")
    args = ap.parse_args()
    out = [breakdown(p) for p in args.results]
    for b in out:
        print(f"{b['file']}: {b['successes']} of {b['episodes']} succeeded")
        for kind, count in b["failures"].items():
            print(f"  {kind}: {count}")
        print(f"  SR if facing were not required: {b['sr_if_facing_were_not_required']} %")
        print(f"  refused moves: {b['refused_moves']}, of them {b['refused_in_runs_of_10_or_more']} in runs of 10 "
              f"or more at one pose; runs (length: count) {b['refused_runs']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
