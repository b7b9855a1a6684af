"""Recorded ``planner_inputs`` sequences: what FILM's agent handed its planner, step by step.

A recording is one compressed ``.npz``: the maps of every step (stored as uint8 where they are 0/1,
which makes a 240 x 240 sequence a few kB), the poses, flags, category names, the episode info given
to ``reset`` and the actions the planner answered. Replaying it through a fresh ``FILMPlanner``
must give the same actions: that is the slot's regression test.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

MAPS = ("map_pred", "exp_pred", "goal", "sem_map_pred")


def save_recording(path: str | Path, episode_info: dict, steps: list[dict], actions: list[int]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    for k, inputs in enumerate(steps):
        for name in MAPS:
            if name in inputs:
                a = np.asarray(inputs[name])
                binary = np.isin(a, (0, 1)).all()
                arrays[f"{k}/{name}"] = a.astype(np.uint8) if binary else a.astype(np.float16)
        arrays[f"{k}/pose_pred"] = np.asarray(inputs["pose_pred"], np.float64)
    meta = {"episode_info": episode_info, "actions": [int(a) for a in actions], "steps": len(steps),
            "flags": [{"found_goal": int(s.get("found_goal", 0)), "wait": bool(s.get("wait", False))} for s in steps]}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)
    return path


def load_recording(path: str | Path) -> tuple[dict, list[dict], list[int]]:
    with np.load(path) as data:
        meta = json.loads(bytes(data["meta"]).decode())
        steps = []
        for k in range(meta["steps"]):
            inputs = {name: data[f"{k}/{name}"].astype(np.float32) for name in MAPS if f"{k}/{name}" in data}
            inputs["pose_pred"] = data[f"{k}/pose_pred"]
            inputs.update(meta["flags"][k])
            steps.append(inputs)
    return meta["episode_info"], steps, meta["actions"]
