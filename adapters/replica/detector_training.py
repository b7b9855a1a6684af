"""Training the ``learned`` detector on recorded replica frames (``film-pip train configs/detector-learned.yaml``).

1. Record ``world.detector_data.episodes`` train-split episodes (once; reused when present).
2. Each frame's instance ids become class ids over a vocabulary of the stuff classes plus every
   object type in those recordings.
3. Train ``SegNet`` with class-balanced cross-entropy on crops (most centred on an object), a
   cosine learning-rate schedule; checkpoint every
   ``train.checkpoint_every`` steps (``--resume`` continues from the last one); export fp16
   safetensors to ``<output_dir>/final``, then report pixel IoU on the shipped valid_unseen recordings.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from adapters.replica.recording import Recording, find_recordings
from film_pip.shipped import shipped_path
from perception.learned import STUFF, SegNet, save_segnet

WIDTH = 24


def frames_and_labels(folders: list[Path], classes: list[str] | None = None):
    """Stacked RGB frames (N, H, W, 3) uint8, class maps (N, H, W) int16 and the class list."""
    recs = [Recording(f) for f in folders]
    if classes is None:
        types = sorted({v for r in recs for v in r.instance_labels.values()} - set(STUFF))
        classes = list(STUFF) + types
    index = {c: i for i, c in enumerate(classes)}
    rgbs, maps = [], []
    for rec in recs:
        lut = np.zeros(max(rec.instance_labels) + 1, np.int16)  # thousands of 300 x 300 maps
        for inst, label in rec.instance_labels.items():
            lut[inst] = index.get(label, 0)  # a class unknown to the vocabulary counts as background
        for fr in rec.frames():
            rgbs.append(fr.rgb)
            maps.append(lut[np.clip(fr.seg, 0, len(lut) - 1)])
    return np.stack(rgbs), np.stack(maps), classes


def object_pixels(labels: np.ndarray) -> list[np.ndarray]:
    """(frame, row, col) of every object pixel, one array per object class that has any."""
    found = np.argwhere(labels >= len(STUFF))
    cls = labels[found[:, 0], found[:, 1], found[:, 2]]
    order = np.argsort(cls, kind="stable")
    found, cls = found[order], cls[order]
    return np.split(found, np.flatnonzero(np.diff(cls)) + 1) if len(found) else []


def crops(rgb: np.ndarray, labels: np.ndarray, objects: list[np.ndarray], n: int, size: int, rng,
          on_object: float = 0.75) -> tuple[torch.Tensor, torch.Tensor]:
    """n random size x size crops (B, 3, size, size) floats and their class maps; a share
    ``on_object`` of them centred on a pixel of an object class drawn uniformly (a class seen in a
    handful of frames is drawn as often as the counter tops)."""
    h, w = rgb.shape[1:3]
    xs, ys = [], []
    for _ in range(n):
        if objects and rng.random() < on_object:
            pixels = objects[rng.integers(len(objects))]
            k, r, c = pixels[rng.integers(len(pixels))]
            r0 = int(np.clip(r - size // 2 + rng.integers(-size // 4, size // 4 + 1), 0, h - size))
            c0 = int(np.clip(c - size // 2 + rng.integers(-size // 4, size // 4 + 1), 0, w - size))
        else:
            k, r0, c0 = rng.integers(len(rgb)), rng.integers(h - size + 1), rng.integers(w - size + 1)
        xs.append(rgb[k, r0:r0 + size, c0:c0 + size])
        ys.append(labels[k, r0:r0 + size, c0:c0 + size])
    x = torch.from_numpy(np.stack(xs)).permute(0, 3, 1, 2).float() / 255.0
    return x, torch.from_numpy(np.stack(ys)).long()


def pixel_iou(model: SegNet, rgb: np.ndarray, labels: np.ndarray, classes: list[str]) -> dict:
    """Mean IoU over object classes present in ``labels`` or predicted, and over everything."""
    model.eval()
    inter, union = np.zeros(len(classes)), np.zeros(len(classes))
    with torch.no_grad():
        for k in range(0, len(rgb), 8):
            x = torch.from_numpy(rgb[k:k + 8]).permute(0, 3, 1, 2).float() / 255.0
            pred = model(x).argmax(1).numpy()
            true = labels[k:k + 8]
            for c in range(len(classes)):
                p, t = pred == c, true == c
                inter[c] += (p & t).sum()
                union[c] += (p | t).sum()
    objects = [c for c in range(len(STUFF), len(classes)) if union[c] > 0]
    return {"object_miou": float(np.mean(inter[objects] / union[objects])) if objects else None,
            "all_miou": float(np.mean(inter[union > 0] / union[union > 0]))}


def train_detector(cfg, resume: bool = False, log=print, progress: bool = True) -> Path:
    from adapters.replica.record import record

    wc, tc = cfg.world, cfg.train
    torch.manual_seed(tc.seed)
    rng = np.random.default_rng(tc.seed)
    out = Path(tc.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    data_dir = shipped_path(wc.detector_data.recordings)
    try:
        folders = find_recordings(data_dir)
    except ValueError:
        d = wc.detector_data
        log(f"recording {d.episodes} {d.split} episodes into {data_dir}")
        folders = record(d.split, d.episodes, data_dir, d.seed, wc.alfred_root, d.max_actions, log=lambda _: None)
    rgb, labels, classes = frames_and_labels(folders)
    log(f"{len(rgb)} frames of {len(folders)} recordings, {len(classes)} classes")
    freq = np.bincount(labels.ravel(), minlength=len(classes)).astype(np.float64)
    weight = torch.tensor(np.where(freq > 0, (freq.sum() / np.maximum(freq, 1)) ** 0.5, 0.0), dtype=torch.float32)
    weight = weight / weight[freq > 0].mean()
    model = SegNet(len(classes), WIDTH)
    optimizer = torch.optim.Adam(model.parameters(), lr=tc.learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, tc.max_steps)
    # objects cover about 1 % of the pixels: most crops are centred on one, the rest are drawn at random
    objects = object_pixels(labels)
    state_path, start, wall = out / "state.pt", 0, 0.0
    if resume and state_path.is_file():
        state = torch.load(state_path, weights_only=True)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        schedule.load_state_dict(state["schedule"])
        start, wall = int(state["step"]), float(state["wall_seconds"])
        log(f"resumed from {state_path} at step {start}")
    (out / "classes.json").write_text(json.dumps(classes))
    log_file = open(out / "log.jsonl", "a")
    crop = 96
    started = time.perf_counter()
    bar = tqdm(range(start, tc.max_steps), desc="train detector", disable=not progress, dynamic_ncols=True)
    model.train()
    for step in bar:
        x, y = crops(rgb, labels, objects, tc.batch_size, crop, rng)
        loss = torch.nn.functional.cross_entropy(model(x), y, weight=weight)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        schedule.step()
        bar.set_postfix(loss=f"{loss.item():.3f}")
        done = step + 1
        if done % tc.log_every == 0:
            log_file.write(json.dumps({"step": done, "loss": round(loss.item(), 4)}) + "\n")
            log_file.flush()
        if done % tc.checkpoint_every == 0 or done == tc.max_steps:
            torch.save({"model": model.state_dict(), "optimizer": optimizer.state_dict(),
                        "schedule": schedule.state_dict(), "step": done,
                        "wall_seconds": wall + time.perf_counter() - started}, state_path)
    wall += time.perf_counter() - started
    final = save_segnet(model, classes, WIDTH, out / "final",
                        training={"steps": tc.max_steps, "frames": len(rgb), "recordings": len(folders),
                                  "wall_seconds": round(wall, 1)})
    h_rgb, h_labels, _ = frames_and_labels(find_recordings(shipped_path(wc.recordings)), classes)
    scores = {"train_wall_seconds": round(wall, 1), "frames": len(rgb),
              "held_out_pixel": pixel_iou(model, h_rgb, h_labels, classes)}
    log_file.write(json.dumps({"final": scores}) + "\n")
    log_file.close()
    log(f"held-out pixel IoU on {wc.recordings}: {json.dumps(scores)}")
    return final
