"""kill -9 at random moments during eval, run and train, each followed by a rerun or ``--resume``.

    python benchmarks/kill_resume.py --kills 20

- eval: ``film-pip eval`` of FMM over fresh CompILE episodes;
- eval-workers: the same with ``--workers 2`` (its clean run is one process);
- run: ``film-pip run configs/replay-fmm.yaml`` over the bundled recordings;
- train: ``film-pip train`` of a tiny PIP planner that checkpoints every few steps.

Each job is run once cleanly, then again into a fresh folder, killed (SIGKILL to its process group) at
a random moment ``--kills`` times, and finished by a last run. The files are then checked against the
clean run's: no result lost, duplicated or corrupted (each line whole JSON, one per id, equal to the
clean line timing aside); for training, one log line per step and final weights identical byte for
byte. The figures go to ``benchmarks/results/kill-resume.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import yaml
from compile_bench import RESULTS, invocation, machine

from film_pip.episode_files import untimed

ROOT = Path(__file__).resolve().parent.parent


def _time_to_first_line(cmd: list[str], written: Path) -> tuple[float, float]:
    """Runs ``cmd`` to its end: (seconds until ``written`` held its first line, seconds in all)."""
    started = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = None
    while proc.poll() is None:
        if first is None and _count(written) > 0:
            first = time.perf_counter() - started
        time.sleep(0.05)
    total = time.perf_counter() - started
    return (first if first is not None else total), total


def _run(cmd: list[str], kill_after: float | None) -> tuple[bool, float]:
    """Runs ``cmd``; with ``kill_after``, SIGKILLs its process group then. (killed, seconds)."""
    started = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        proc.wait(timeout=kill_after)
        return False, time.perf_counter() - started
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return True, time.perf_counter() - started


def _lines(path: Path) -> tuple[list[dict], int]:
    """The whole JSON lines of a file and how many were not whole."""
    rows, bad = [], 0
    for line in path.read_text(errors="replace").splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            bad += 1
    return rows, bad


def _compare(clean: Path, killed: Path) -> dict:
    a, _ = _lines(clean)
    b, corrupted = _lines(killed)
    ids = [r["id"] for r in b]
    by_id = {r["id"]: untimed(r) for r in a}
    return {"lines": len(b), "expected": len(a), "lost": len(set(by_id) - set(ids)),
            "duplicated": len(ids) - len(set(ids)), "corrupted": corrupted,
            "different": sum(1 for r in b if r["id"] in by_id and untimed(r) != by_id[r["id"]])}


def _count(path: Path) -> int:
    return len(path.read_bytes().splitlines()) if path.is_file() else 0


def _killed_runs(first: list[str], resume: list[str], begun, finished, kills: int, window: tuple[float, float],
                 rng: random.Random, written: Path) -> dict:
    """Kills the job at a uniform moment of ``window`` seconds after each start, until ``kills`` kills have
    landed or a start finished first; then runs it to the end. ``begun()``: whether to resume. A kill
    "mid-work" came after the attempt had added lines to ``written``."""
    moments, mid_work = [], 0
    while len(moments) < kills:
        moment = rng.uniform(*window)
        before = _count(written)
        killed, _ = _run(resume if begun() else first, moment)
        if not killed:
            break
        moments.append(round(moment, 2))
        mid_work += _count(written) > before
    if not finished():
        _run(resume if begun() else first, None)
    return {"kills": len(moments), "kills_mid_work": mid_work, "kill_moments_s": moments}


def eval_job(work: Path, kills: int, rng: random.Random, n: int, extra: tuple[str, ...] = ()) -> dict:
    """``extra``: ``--workers 2`` for the sharded evaluation, whose clean run is one process."""
    eps = work / "episodes.jsonl"
    out = subprocess.run(["film-pip", "episodes", "compile", "--setting", "mo1g", "--n", str(n), "--seed", "17"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    eps.write_text(out)
    base = ["film-pip", "eval", "configs/compile-mo1g.yaml", "planner.type=fmm", "--episodes", str(eps), "--quiet"]
    _, seconds = _run(base + ["--output", str(work / "clean.jsonl")], None)
    cmd = base + ["--output", str(work / "k.jsonl"), *extra]
    window = (0.5, 5.0 + 1.5 * seconds / kills)
    if extra:  # the sharded run starts its workers first: its kills fall after its own first line
        first, total = _time_to_first_line(base + ["--output", str(work / "sharded.jsonl"), *extra],
                                           work / "sharded.jsonl")
        window = (0.9 * first, first + 1.5 * (total - first) / kills)
    result = _killed_runs(cmd, cmd, lambda: True, lambda: False, kills, window, rng, work / "k.jsonl")
    result["kill_window_s"] = [round(w, 2) for w in window]
    result.update(clean_seconds=round(seconds, 1), results=_compare(work / "clean.jsonl", work / "k.jsonl"),
                  metrics=_compare(work / "clean.metrics.jsonl", work / "k.metrics.jsonl"))
    clean, killed = (json.loads((work / f).read_text()) for f in ("clean.summary.json", "k.summary.json"))
    result["summary_equal"] = untimed(clean) == untimed(killed)
    return result


def run_job(work: Path, kills: int, rng: random.Random) -> dict:
    base = ["film-pip", "run", "configs/replay-fmm.yaml", "world.gif=false", "--quiet"]
    _, seconds = _run(base + ["--output", str(work / "clean")], None)
    cmd = base + ["--output", str(work / "k")]
    result = _killed_runs(cmd, cmd, lambda: True, lambda: False, kills, (0.5, 5.0 + 1.5 * seconds / kills), rng,
                          work / "k" / "results.jsonl")
    result.update(clean_seconds=round(seconds, 1), results=_compare(work / "clean" / "results.jsonl",
                                                                    work / "k" / "results.jsonl"))
    return result


def _tiny_train_config(work: Path, name: str) -> Path:
    cfg = {"world": {"type": "compile", "setting": "mo1g", "size": [8, 8], "max_steps": 24},
           "planner": {"type": "pip", "checkpoint": str(work / name / "final"), "num_inference_steps": 2},
           "text_encoder": {"type": "onehot"},
           "model": {"block_out_channels": [8, 16], "down_block_types": ["CrossAttnDownBlock2D", "DownBlock2D"],
                     "up_block_types": ["UpBlock2D", "CrossAttnUpBlock2D"], "layers_per_block": 1,
                     "attention_head_dim": 2, "norm_num_groups": 8, "prediction_type": "sample"},
           "data": {"episodes": 200, "seed": 3, "phrasings": "train"},
           "train": {"output_dir": str(work / name), "max_steps": 800, "batch_size": 8, "checkpoint_every": 25,
                     "warmup_steps": 1, "log_every": 1, "num_threads": 1}}
    path = work / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*.safetensors")):
        h.update(f.read_bytes())
    return h.hexdigest()


def train_job(work: Path, kills: int, rng: random.Random) -> dict:
    clean_cfg, k_cfg = _tiny_train_config(work, "clean"), _tiny_train_config(work, "k")
    _, seconds = _run(["film-pip", "train", str(clean_cfg)], None)
    first, resume = ["film-pip", "train", str(k_cfg)], ["film-pip", "train", str(k_cfg), "--resume"]
    result = _killed_runs(first, resume, lambda: any((work / "k").glob("checkpoint-*")),
                          lambda: (work / "k" / "final").is_dir(), kills, (2.0, 8.0 + 1.5 * seconds / kills), rng,
                          work / "k" / "log.jsonl")
    steps = [r["step"] for r in _lines(work / "k" / "log.jsonl")[0] if "step" in r and "loss" in r]
    clean_steps = [r["step"] for r in _lines(work / "clean" / "log.jsonl")[0] if "step" in r and "loss" in r]
    return {**result, "clean_seconds": round(seconds, 1), "log_steps": len(steps), "expected_steps": len(clean_steps),
            "duplicated_steps": len(steps) - len(set(steps)), "lost_steps": len(set(clean_steps) - set(steps)),
            "final_weights_identical": _digest(work / "clean" / "final") == _digest(work / "k" / "final")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--episodes", type=int, default=10000, help="CompILE episodes for the eval job")
    ap.add_argument("--seed", type=int, default=0, help="of the kill moments")
    ap.add_argument("--jobs", nargs="*", default=["eval", "run", "train"])
    args = ap.parse_args()
    rng = random.Random(args.seed)
    previous = RESULTS / "kill-resume.json"
    jobs = json.loads(previous.read_text())["jobs"] if previous.is_file() else {}  # a rerun of some jobs keeps the rest
    result = {"command": invocation(), "machine": machine(), "date": time.strftime("%Y-%m-%d"), "jobs": jobs}
    with tempfile.TemporaryDirectory() as tmp:
        for job in args.jobs:
            work = Path(tmp) / job
            work.mkdir()
            started = time.perf_counter()
            figures = {"eval": lambda: eval_job(work, args.kills, rng, args.episodes),
                       "eval-workers": lambda: eval_job(work, args.kills, rng, args.episodes, ("--workers", "2")),
                       "run": lambda: run_job(work, args.kills, rng),
                       "train": lambda: train_job(work, args.kills, rng)}[job]()
            figures["wall_seconds"] = round(time.perf_counter() - started, 1)
            figures["command"] = invocation()
            result["jobs"][job] = figures
            print(job, json.dumps(figures))
            RESULTS.mkdir(parents=True, exist_ok=True)
            (RESULTS / "kill-resume.json").write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
