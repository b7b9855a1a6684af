"""Issue 34's measurements: sharded evaluation and two-process training against one process, on this machine.

    python benchmarks/scale_out.py eval --name mo1g --config configs/compile-mo1g.yaml \\
        --episodes benchmarks/episodes/mo1g-canonical-n1000-seed100.jsonl --workers 2 --repeats 2
    python benchmarks/scale_out.py train --config configs/compile-mo1g.yaml --steps 150
    python benchmarks/scale_out.py curve --one benchmarks/results/train-logs/compile-mo1g.jsonl \\
        --two runs/compile-mo1g-2proc/log.jsonl

``eval`` runs ``film-pip eval`` one process and ``--workers N``, alternating, ``--repeats`` times each; every
result file must equal the first one-process file line for line, timing fields aside. ``train`` times the
same config in one process (batch B) and in two (batch B/2 each: the same effective batch), from the run
log's wall clock, skipping the first 25 steps. ``curve`` compares two learning curves of the same config.
Each writes ``benchmarks/results/scale-out-<what>.json``; ``render_results.py`` puts them in RESULTS.md.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from compile_bench import RESULTS, invocation, machine  # noqa: E402
from film_pip.episode_files import untimed  # noqa: E402


def _lines(path: Path) -> list[dict]:
    return [untimed(json.loads(line)) for line in path.read_text().splitlines() if line.strip()]


def _stats(xs: list[float]) -> dict:
    return {"median": round(statistics.median(xs), 3), "mean": round(statistics.fmean(xs), 3),
            "values": [round(x, 3) for x in xs]}


def _save(what: str, payload: dict) -> None:
    payload = {"machine": machine(), "command": invocation(), "date": time.strftime("%Y-%m-%d"), **payload}
    (RESULTS / f"scale-out-{what}.json").write_text(json.dumps(payload, indent=2))
    print(json.dumps(payload, indent=2))


def eval_ratio(args) -> None:
    work = Path(tempfile.mkdtemp(prefix="scale-out-"))
    walls: dict[str, list[float]] = {"one": [], "workers": []}
    files: list[tuple[str, Path]] = []
    for r in range(args.repeats):
        for mode in ("one", "workers"):
            out = work / f"{mode}-{r}.jsonl"
            cmd = ["film-pip", "eval", args.config, *args.overrides, "--episodes", args.episodes,
                   "--output", str(out), "--quiet"] + (["--workers", str(args.workers)] if mode == "workers" else [])
            started = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, check=True)
            walls[mode].append(time.perf_counter() - started)
            files.append((mode, out))
            print(f"{mode} #{r}: {walls[mode][-1]:.1f}s", flush=True)
    reference = _lines(files[0][1])
    identical = {f"{mode} {p.stem}": _lines(p) == reference for mode, p in files}
    kept = RESULTS / "runs" / f"scale-out-{args.name}.jsonl"
    kept.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(files[0][1], kept)
    ratios = [a / b for a, b in zip(walls["one"], walls["workers"])]
    _save(f"eval-{args.name}", {
        "config": args.config, "overrides": args.overrides, "episodes_file": args.episodes,
        "episodes": len(reference), "workers": args.workers,
        "one_process_seconds": _stats(walls["one"]), "workers_seconds": _stats(walls["workers"]),
        "speedup": _stats(ratios), "identical_to_one_process_untimed": identical,
        "all_identical": all(identical.values()), "results_file": str(kept.relative_to(ROOT))})
    shutil.rmtree(work, ignore_errors=True)


def _step_seconds(log: Path, skip: int = 25) -> list[float]:
    rows = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    rows = [r for r in rows if "step" in r and "loss" in r and r["step"] >= skip]
    return [(b["wall_seconds"] - a["wall_seconds"]) / (b["step"] - a["step"]) for a, b in zip(rows, rows[1:])]


def train_ratio(args) -> None:
    from film_pip.config import load_config

    batch = load_config(ROOT / args.config).train.batch_size
    work = Path(tempfile.mkdtemp(prefix="scale-out-train-"))
    runs = {"one": ([], batch), "two": (["--num-processes", "2"], batch // 2)}
    per_step = {}
    for name, (flags, b) in runs.items():
        out = work / name
        cmd = ["film-pip", "train", args.config, f"train.max_steps={args.steps}", f"train.batch_size={b}",
               "train.eval_every=0", "train.lr_scaling=none", f"train.output_dir={out}", *flags]
        subprocess.run(cmd, cwd=ROOT, check=True)
        per_step[name] = _step_seconds(out / "log.jsonl")
    one, two = statistics.median(per_step["one"]), statistics.median(per_step["two"])
    _save("train", {"config": args.config, "steps": args.steps, "effective_batch": batch,
                    "one_process": {"batch": batch, "seconds_per_step": _stats(per_step["one"])},
                    "two_processes": {"batch_each": batch // 2, "seconds_per_effective_step": _stats(per_step["two"])},
                    "two_over_one_median": round(two / one, 3),
                    "two_over_one_mean": round(statistics.fmean(per_step["two"]) / statistics.fmean(per_step["one"]), 3)})
    shutil.rmtree(work, ignore_errors=True)


def curve(args) -> None:
    def losses(path: Path) -> dict[int, float]:
        rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
        return {r["step"]: r["loss"] for r in rows if "step" in r and "loss" in r}

    def evals(path: Path) -> dict[int, dict]:
        rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
        return {r["eval"]["step"]: untimed(r["eval"]) for r in rows if "eval" in r}

    one, two = losses(args.one), losses(args.two)
    steps = sorted(set(one) & set(two))
    window = 10  # loss rows (25 steps each) per comparison window: the noise is the spread inside one
    blocks = []
    for k in range(0, len(steps) - window + 1, window):
        block = steps[k:k + window]
        a, b = [one[s] for s in block], [two[s] for s in block]
        noise = statistics.pstdev(a) + statistics.pstdev(b)
        blocks.append({"steps": [block[0], block[-1]], "one_mean": round(statistics.fmean(a), 5),
                       "two_mean": round(statistics.fmean(b), 5),
                       "difference": round(statistics.fmean(b) - statistics.fmean(a), 5),
                       "noise": round(noise, 5),
                       "within_noise": abs(statistics.fmean(b) - statistics.fmean(a)) <= noise})
    _save("curve", {"one_process_log": args.one, "two_process_log": args.two, "windows": blocks,
                    "all_within_noise": all(b["within_noise"] for b in blocks),
                    "evals_one": evals(args.one), "evals_two": evals(args.two)})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    e = sub.add_parser("eval")
    e.add_argument("--name", required=True)
    e.add_argument("--config", required=True)
    e.add_argument("--episodes", required=True)
    e.add_argument("--workers", type=int, default=2)
    e.add_argument("--repeats", type=int, default=2)
    e.add_argument("overrides", nargs="*")
    t = sub.add_parser("train")
    t.add_argument("--config", required=True)
    t.add_argument("--steps", type=int, default=150)
    c = sub.add_parser("curve")
    c.add_argument("--one", required=True)
    c.add_argument("--two", required=True)
    args = ap.parse_args()
    {"eval": eval_ratio, "train": train_ratio, "curve": curve}[args.what](args)


if __name__ == "__main__":
    main()
