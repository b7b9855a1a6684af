"""Trains the FILM slot's instance ranker (``adapters/film/instance_ranker.py``) on ALFRED's train split.

    python -m adapters.alfred.ranker_training --out adapters/film/rankers/alfred-train

One example per train-split navigation episode whose fully observed start map shows several instances of
the target's type: the instances' features where the agent starts, the step's and the next step's
sentence embeddings, and which instance the expert walked to (the one nearest the target object). The
floor plans ``configs/alfred-nav-pip.yaml`` holds out (``world.holdout_floor_plans``) stay out; the ranker's
accuracy on their episodes is printed after every epoch. The folder is written whole or not at all, and an
existing one is never overwritten.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from adapters.alfred.data import AlfredDataError, floor_plan_of, iter_trajectories, load_floor_plan, \
    resolve_root, trajectory_files
from adapters.alfred.episodes import EpisodeError, build_episodes
from adapters.alfred.scene import build_scene
from adapters.alfred.task import AlfredNavTask
from adapters.alfred.visibility import RayView
from adapters.film.instance_ranker import InstanceRanker, InstanceRankerModel, candidate_features, goal_instances
from adapters.film.planner import canvas_request


def examples(files: list[Path], root: Path, map_size: int, desc: str) -> list[dict]:
    """The episodes of ``files`` with several goal instances on the full start map, as ranker examples."""
    out = []
    for traj in tqdm(iter_trajectories("train", root, files=files), total=len(files), desc=desc, dynamic_ncols=True):
        if isinstance(traj, AlfredDataError):
            print(f"skipped: {traj}")
            continue
        try:
            scene = build_scene(traj, load_floor_plan(traj.floor_plan, root), map_size)
        except AlfredDataError as err:
            print(f"skipped: {err}")
            continue
        categories = scene.object_types()
        for ep in build_episodes(traj):
            if isinstance(ep, EpisodeError):
                continue
            task = AlfredNavTask(ep, scene, "full", RayView())
            inputs = task.planner_inputs(categories)
            request = canvas_request(inputs, categories, ep.instruction, task.visited,
                                     scene.frame.film_o(ep.start_pose.rotation))
            parts, n = goal_instances(inputs["goal"])
            if n < 2:
                continue
            rows, cols = np.nonzero(parts)
            k = int(np.argmin(np.hypot(rows - task.target_cell[0], cols - task.target_cell[1])))
            out.append({"features": candidate_features(request, ep.target.type, parts, n, ep.instruction,
                                                       ep.next_instruction),
                        "label": int(parts[rows[k], cols[k]]) - 1, "step": ep.instruction,
                        "next": ep.next_instruction})
    return out


def batch(items: list[dict], ranker: InstanceRanker) -> tuple[torch.Tensor, ...]:
    width = max(len(e["features"]) for e in items)
    dim = items[0]["features"].shape[1]
    feats = np.zeros((len(items), width, dim), np.float32)
    mask = np.zeros((len(items), width), bool)
    for i, e in enumerate(items):
        feats[i, : len(e["features"])] = e["features"]
        mask[i, : len(e["features"])] = True
    texts = list(dict.fromkeys(t for e in items for t in (e["step"], e["next"])))
    for start in range(0, len(texts), 256):  # one encoder call per 256 sentences; text_vector reads the cache
        ranker.embed(texts[start: start + 256])
    text = np.stack([ranker.text_vector(e["step"], e["next"]) for e in items]).astype(np.float32)
    labels = torch.tensor([e["label"] for e in items])
    return torch.from_numpy(feats), torch.from_numpy(mask), torch.from_numpy(text), labels


def accuracy(model: InstanceRankerModel, data: tuple[torch.Tensor, ...]) -> float:
    model.eval()
    with torch.no_grad():
        return float((model(*data[:3]).argmax(1) == data[3]).float().mean())


def train(args: argparse.Namespace) -> dict:
    from film_pip.config import load_config

    out = Path(args.out)
    if out.exists():
        raise SystemExit(f"{out}: exists; give another --out (an earlier ranker is never overwritten)")
    root = resolve_root(args.alfred_root)
    held = set(load_config(args.holdout_from).world.holdout_floor_plans)
    files = trajectory_files("train", root)[: args.limit]
    train_set = examples([f for f in files if floor_plan_of(f) not in held], root, args.map_size, "train scenes")
    holdout = examples([f for f in files if floor_plan_of(f) in held], root, args.map_size, "holdout scenes")
    if not train_set:
        raise SystemExit("no train-split episode has several instances of its target on the map")
    feats = np.concatenate([e["features"] for e in train_set])
    torch.manual_seed(args.seed)
    model = InstanceRankerModel(feature_mean=feats.mean(0).tolist(), feature_std=(feats.std(0) + 1e-6).tolist(),
                                hidden=args.hidden, text_proj=args.text_proj, dropout=args.dropout)
    ranker = InstanceRanker(model)
    data = batch(train_set, ranker)
    held_data = batch(holdout, ranker) if holdout else None
    opt = torch.optim.AdamW(model.parameters(), lr=args.learning_rate, weight_decay=args.weight_decay)
    rng = np.random.default_rng(args.seed)
    log = []
    started = time.time()
    for epoch in range(1, args.epochs + 1):
        model.train()
        order = rng.permutation(len(train_set))
        total = 0.0
        for start in range(0, len(order), args.batch_size):
            idx = torch.from_numpy(order[start: start + args.batch_size])
            scores = model(data[0][idx], data[1][idx], data[2][idx])
            loss = torch.nn.functional.cross_entropy(scores, data[3][idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        row = {"epoch": epoch, "loss": round(total / len(order), 4), "train_accuracy": round(accuracy(model, data), 4),
               "holdout_accuracy": None if held_data is None else round(accuracy(model, held_data), 4),
               "seconds": round(time.time() - started, 1)}
        log.append(row)
        print(json.dumps(row), flush=True)
    tmp = out.with_name(out.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    model.half().save_pretrained(tmp)
    (tmp / "training.json").write_text(json.dumps({
        "command": "python -m adapters.alfred.ranker_training " + " ".join(args.argv), "examples": len(train_set),
        "holdout_examples": len(holdout), "held_out_floor_plans": sorted(held), "log": log}, indent=1) + "\n")
    os.replace(tmp, out)
    return log[-1]


def main(argv: list[str] | None = None) -> None:
    import sys

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="the folder to write (must not exist)")
    p.add_argument("--alfred-root", default=None)
    p.add_argument("--holdout-from", default=str(Path(__file__).resolve().parents[2] / "configs" / "alfred-nav-pip.yaml"),
                   help="a config whose world.holdout_floor_plans stay out of training")
    p.add_argument("--limit", type=int, default=None, help="only the first N train-split trajectories")
    p.add_argument("--map-size", type=int, default=48)
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--batch-size", type=int, default=128)
    p.add_argument("--learning-rate", type=float, default=1e-3)
    p.add_argument("--weight-decay", type=float, default=1e-2)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--text-proj", type=int, default=32)
    p.add_argument("--dropout", type=float, default=0.1)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    train(args)


if __name__ == "__main__":
    main()
