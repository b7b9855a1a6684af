"""``film-pip train --num-processes 2``: two processes (torchrun, gloo on CPU) train one planner, each on its
own shard of the states; only the main process writes; ``--resume`` continues a two-process run."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import yaml
from safetensors.torch import load_file

from tests.conftest import TINY_MODEL


def _config(tmp_path, name: str, **train) -> str:
    cfg = {"world": {"type": "compile", "setting": "mo1g", "size": [8, 8], "max_steps": 24},
           "planner": {"type": "pip", "checkpoint": str(tmp_path / name / "final"), "num_inference_steps": 2},
           "text_encoder": {"type": "onehot"}, "model": dict(TINY_MODEL),
           "data": {"episodes": 40, "seed": 3, "phrasings": "train"},
           "train": {"output_dir": str(tmp_path / name), "max_steps": 6, "batch_size": 4, "checkpoint_every": 3,
                     "warmup_steps": 1, "log_every": 1, "num_threads": 1, **train}}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def _train(config: str, *extra: str) -> subprocess.CompletedProcess:
    res = subprocess.run([sys.executable, "-m", "film_pip.cli", "train", config, "--num-processes", "2", *extra],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-4000:]
    return res


def _weights(folder) -> dict:
    return {k: v for f in sorted(folder.rglob("*.safetensors")) for k, v in load_file(str(f)).items()}


def test_two_processes_train_one_planner_and_resume(tmp_path):
    res = _train(_config(tmp_path, "a"))
    run = tmp_path / "a"
    log = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log if "loss" in r] == [1, 2, 3, 4, 5, 6]  # one line per step: the main process's
    # the learning-rate schedule advances once per step, as in one process (warm-up 1, cosine over 6 steps)
    import math

    lrs = [r["lr"] for r in log if "loss" in r]
    expected = [2e-3 * 0.5 * (1 + math.cos(math.pi * (s - 1) / 5)) for s in range(1, 7)]
    assert all(abs(a - b) < 1e-9 for a, b in zip(lrs, expected)), lrs
    assert "2 processes x batch 4 = effective batch 8" in res.stderr
    meta = json.loads((run / "final" / "planner_config.json").read_text())
    training = meta["meta"]["training"] if "meta" in meta else meta["training"]
    assert training["processes"] == 2 and training["effective_batch_size"] == 8
    assert abs(training["learning_rate"] - 2e-3) < 1e-12  # train.lr_scaling: linear
    assert sorted(p.name for p in run.glob("checkpoint-*")) == ["checkpoint-3", "checkpoint-6"]
    # a run stopped after step 3, resumed in two processes: the same weights as the uninterrupted one
    shutil.copytree(run, tmp_path / "b")
    b = tmp_path / "b"
    shutil.rmtree(b / "final")
    shutil.rmtree(b / "checkpoint-6")
    (b / "latest").write_text("checkpoint-3")
    config_b = _config(tmp_path, "b")
    res = _train(config_b, "--resume")
    assert "resumed from" in res.stderr and "at step 3" in res.stderr
    a_w, b_w = _weights(run / "final"), _weights(b / "final")
    assert a_w.keys() == b_w.keys() and all((a_w[k] == b_w[k]).all() for k in a_w)


def test_the_shards_are_disjoint_and_cover_the_states():
    """Process k of N draws from states k, k + N, ...: the training loop's index rule."""
    import torch

    n, processes = 23, 3
    drawn = []
    for rank in range(processes):
        shard = max(1, (n - rank + processes - 1) // processes)
        idx = torch.arange(shard) * processes + rank
        assert idx.max() < n
        drawn.append(set(idx.tolist()))
    assert set.union(*drawn) == set(range(n)) and sum(len(d) for d in drawn) == n
