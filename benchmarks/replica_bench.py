"""The egocentric pipeline: replayed recordings and the closed-loop agent in replica scenes (issue 4).

    python benchmarks/replica_bench.py replay                     # the shipped recordings, PIP / FMM / noisy depth / learned
    python benchmarks/replica_bench.py replay --recordings DIR    # other recordings (film-pip record), e.g. more held-out ones
    python benchmarks/replica_bench.py closed-loop --n 60         # live agent vs map level, same episodes

``closed-loop`` draws ``n`` valid_unseen episodes (seeded) from the 20-trajectory sample of
``alfred_bench.py`` and plays each with PIP and FMM twice: at map level (docs/worlds.md's ray-cast
view) and live in the replica (rendered frames -> perception -> mapping). Results are appended per
episode, so a killed run resumes; figures go to ``benchmarks/results/replica-*.json``.
"""

from __future__ import annotations

import argparse
import json
import random
import time
from pathlib import Path

from alfred_bench import EPISODES, episode_file
from compile_bench import RESULTS, machine
from film_pip import registry
from film_pip.config import load_config
from film_pip.planners import build_planner

ROOT = Path(__file__).resolve().parent.parent

CLOSED_LOOP_ROWS = {
    "PIP, map level": ("configs/alfred-nav-pip.yaml", []),
    "FMM, map level": ("configs/alfred-nav-fmm.yaml", []),
    "PIP, closed loop in the replica": ("configs/replica-pip.yaml", []),
    "FMM, closed loop in the replica": ("configs/replica-fmm.yaml", []),
    "PIP, closed loop in the replica, learned perception": ("configs/replica-pip.yaml", ["world.detector.type=learned"]),
}
REPLAY_ROWS = {
    "PIP, replay perception": ("configs/replay-pip.yaml", []),
    "FMM, replay perception": ("configs/replay-fmm.yaml", []),
    "PIP, noisy depth (sigma 5 %, 2 % dropout)": (
        "configs/replay-pip.yaml", ["world.depth.type=noisy", "world.depth.sigma=0.05", "world.depth.dropout=0.02"]),
    "PIP, learned perception (builtin:replica-seg)": ("configs/replay-pip.yaml", ["world.detector.type=learned"]),
}


def slug(name: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in name.lower()).strip("-").replace("--", "-")


def wanted(name: str, rows: list[str] | None, table: dict) -> bool:
    """A row is run when no rows are named, when it is named exactly, or when a name that is not a
    row's own is a substring of it."""
    if not rows:
        return True
    names = {n.lower() for n in table}
    return any(r.lower() == name.lower() or (r.lower() not in names and r.lower() in name.lower()) for r in rows)


def closed_loop(args) -> None:
    source = episode_file("valid_unseen", 20, 300)
    lines = [line for line in source.read_text().splitlines() if line.strip()]
    picked = sorted(random.Random(args.seed).sample(range(len(lines)), min(args.n, len(lines))))
    eps = EPISODES / f"replica-valid_unseen-n{args.n}-seed{args.seed}.jsonl"
    eps.write_text("".join(lines[i] + "\n" for i in picked))
    rows = {}
    for name, (config, overrides) in CLOSED_LOOP_ROWS.items():
        if not wanted(name, args.rows, CLOSED_LOOP_ROWS):
            continue
        cfg = load_config(ROOT / config, overrides)
        world = registry.worlds.get(cfg.world.type)(cfg.world)
        out = RESULTS / "runs" / f"replica-n{args.n}-seed{args.seed}-{slug(name)}.jsonl"
        out.parent.mkdir(parents=True, exist_ok=True)
        started = time.perf_counter()
        summary = world.evaluate(build_planner(cfg.planner), world.read(eps), output=out, progress=True)
        summary["wall_seconds"] = round(time.perf_counter() - started, 1)
        summary["machine"] = machine() + (f", {args.load}" if args.load else "")  # rows may come from several runs
        summary["command"] = (f"film-pip eval {config} {' '.join(overrides)} --episodes {eps.relative_to(ROOT)} "
                              f"--output {out.name}").replace("  ", " ")
        rows[name] = summary
        print(name, json.dumps({k: summary.get(k) for k in ("sr", "plw_sr", "collisions", "ms_per_step")}))
    save(f"replica-closed-loop-n{args.n}-seed{args.seed}.json", rows,
         {"episodes": str(eps.relative_to(ROOT)), **({"load": args.load} if args.load else {})})


def replay(args) -> None:
    rows = {}
    shipped = args.recordings == "tests/data/recordings"
    tag = "" if shipped else f"-{slug(Path(args.recordings).name)}"
    for name, (config, overrides) in REPLAY_ROWS.items():
        if not wanted(name, args.rows, REPLAY_ROWS):
            continue
        overrides = overrides + ([] if shipped else [f"world.recordings={args.recordings}"])
        cfg = load_config(ROOT / config, overrides)
        world = registry.worlds.get(cfg.world.type)(cfg.world)
        out = RESULTS / "runs" / f"replay{tag}-{slug(name)}"
        for f in ("results.jsonl", "results.metrics.jsonl", "results.summary.json"):
            (out / f).unlink(missing_ok=True)
        started = time.perf_counter()
        summary = world.run(build_planner(cfg.planner), out, progress=False)
        summary["wall_seconds"] = round(time.perf_counter() - started, 1)
        summary["command"] = f"film-pip run {config} {' '.join(overrides)}".strip()
        rows[name] = summary
        print(name, json.dumps(summary))
    first = next(iter(rows.values()), None)  # every row replays the same recordings
    about = args.about or (f"{first['episodes']} recordings, {first['frames']} frames" if first else "")
    save(f"replica-replay{tag}.json", rows, {"recordings": args.recordings, "about": about})


def save(filename: str, rows: dict, extra: dict) -> None:
    """Merge rows into a results file; the file's first machine and load stay (each row of a later run
    names its own machine)."""
    path = RESULTS / filename
    before = json.loads(path.read_text()) if path.is_file() else {}
    head = {"machine": machine(), **extra}
    if before.get("rows"):
        head = {**head, **{k: v for k, v in before.items() if k in ("machine", "load")}}
    path.write_text(json.dumps({**head, "rows": {**before.get("rows", {}), **rows}}, indent=2))
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("closed-loop")
    s.add_argument("--n", type=int, default=60)
    s.add_argument("--seed", type=int, default=400)
    s.add_argument("--rows", nargs="*", default=None, help="row names, or substrings of them, to run")
    s.add_argument("--load", default="", help="what else ran on the machine, for the timing columns")
    s.set_defaults(fn=closed_loop)
    s = sub.add_parser("replay")
    s.add_argument("--recordings", default="tests/data/recordings",
                   help="a folder of recordings (film-pip record); results go to their own file")
    s.add_argument("--rows", nargs="*", default=None, help="row names, or substrings of them, to run")
    s.add_argument("--about", default="", help="how the recordings were made, for the table's header")
    s.set_defaults(fn=replay)
    args = parser.parse_args()
    args.fn(args)


if __name__ == "__main__":
    main()
