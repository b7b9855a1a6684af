"""Training steps per second of the CompILE MO1G planner on a GPU against the CPU, in one run.

    python benchmarks/gpu_train_speed.py --steps 200          # on a machine with a CUDA GPU
    python benchmarks/gpu_train_speed.py --steps 50 --cpu-only  # the CPU half alone

Each device trains ``configs/compile-mo1g.yaml`` (the shipped recipe: batch 64, its data) for ``--steps``
steps from scratch into a fresh folder, with no learning-curve evaluation, through ``film-pip train``
itself (accelerate picks the GPU when there is one; ``CUDA_VISIBLE_DEVICES=`` hides it for the CPU run).
The steps per second come from the run's own log (``wall_seconds`` at each logged step), skipping the first
``--warmup`` steps (CUDA start-up, allocator). The data set is built once and shared. Figures go to
``benchmarks/results/gpu-train-speed.json``; without a GPU the file says so and holds the CPU figure only.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from compile_bench import RESULTS, invocation, machine

ROOT = Path(__file__).resolve().parent.parent


def _train(out: Path, steps: int, env: dict, dataset: Path | None) -> list[dict]:
    if dataset is not None and dataset.is_dir():  # the same states for both devices, built once
        shutil.copytree(dataset, out / "dataset")
    cmd = ["film-pip", "train", "configs/compile-mo1g.yaml", f"train.output_dir={out}", f"train.max_steps={steps}",
           "train.eval_every=0", "train.log_every=10", f"train.checkpoint_every={steps}"]
    subprocess.run(cmd, cwd=ROOT, env=env, check=True)
    return [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines() if '"loss"' in line]


def _rate(log: list[dict], warmup: int) -> dict:
    rows = [r for r in log if r["step"] > warmup]
    spans = [(b["wall_seconds"] - a["wall_seconds"]) / (b["step"] - a["step"]) for a, b in zip(rows, rows[1:])]
    return {"steps_per_second_median": round(1.0 / statistics.median(spans), 3),
            "steps_per_second_mean": round(1.0 / statistics.fmean(spans), 3), "intervals": len(spans)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--cpu-only", action="store_true")
    args = ap.parse_args()
    import torch

    gpu = torch.cuda.is_available() and not args.cpu_only
    result = {"command": invocation(), "machine": machine(), "date": time.strftime("%Y-%m-%d"),
              "steps": args.steps, "gpu": torch.cuda.get_device_name(0) if gpu else None}
    with tempfile.TemporaryDirectory() as tmp:
        devices = (["cuda"] if gpu else []) + ["cpu"]
        dataset = None
        for device in devices:
            env = dict(os.environ)
            if device == "cpu":
                env["CUDA_VISIBLE_DEVICES"] = ""
            out = Path(tmp) / device
            log = _train(out, args.steps, env, dataset)
            dataset = out / "dataset"
            result[device] = _rate(log, args.warmup)
            print(device, json.dumps(result[device]))
    if gpu:
        result["gpu_over_cpu_median"] = round(result["cuda"]["steps_per_second_median"]
                                              / result["cpu"]["steps_per_second_median"], 2)
    else:
        result["note"] = "no CUDA GPU on this machine: the CPU figure only"
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "gpu-train-speed.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
