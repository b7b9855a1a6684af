"""How well the map level's visibility model matches what the replica's camera sees (issues 3 and 4).

    python benchmarks/visibility_check.py --episodes 60

Walks the expert's poses of valid_unseen episodes (the 20-trajectory sample of ``alfred_bench.py``),
renders each pose in the replica, and compares, pose by pose:
- canvas cells: those the camera's depth points fall in, against the map level's visible cells;
- objects: those with at least 20 pixels in the frame, against those whose cell is visible.
Figures go to ``benchmarks/results/visibility-check.json``.
"""

from __future__ import annotations

import argparse
import json
import random
import time
from pathlib import Path

from tqdm.auto import tqdm

from alfred_bench import episode_file
from compile_bench import RESULTS, machine
from adapters.film.geometry import integrate
from adapters.alfred.visibility import CameraView, RayView
from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
from adapters.replica.scene import ReplicaScene

ROOT = Path(__file__).resolve().parent.parent

MODELS = {
    "ray, 1 m into non-free space (world.visibility=ray)": RayView(see_into_m=1.0),
    "ray, non-free space blocks (world.visibility=ray world.see_into_m=0)": RayView(see_into_m=0.0),
    "camera over walls, furniture and objects (world.visibility=camera)": CameraView(),
}
MIN_PIXELS = 20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    world = AlfredNavWorld(AlfredNavWorldConfig())
    eps = [e for e in world.read(episode_file("valid_unseen", 20, 300)) if not isinstance(e, Exception)]
    eps = random.Random(args.seed).sample(eps, min(args.episodes, len(eps)))
    totals = {m: dict(inter=0, union=0, cam=0, model=0, obj_both=0, obj_cam=0, obj_model=0) for m in MODELS}
    started, replica, key, poses_n = time.perf_counter(), None, None, 0
    for ep in tqdm(sorted(eps, key=lambda e: e.trajectory_key), desc="episodes", dynamic_ncols=True):
        scene = world.scene(ep)
        if key != ep.trajectory_key:
            if replica is not None:
                replica.close()
            replica, key = ReplicaScene(scene), ep.trajectory_key
        for pose in integrate(ep.start_pose, ep.expert_actions):
            cell = scene.frame.cell(pose.ix, pose.iz)
            if not scene.frame.inside(cell):
                continue
            poses_n += 1
            cam_cells, cam_objects = replica.camera_sees(pose, MIN_PIXELS)
            for name, view in MODELS.items():
                vis, objs = view.look(scene, cell, scene.frame.film_o(pose.rotation))
                t = totals[name]
                t["inter"] += int((vis & cam_cells).sum())
                t["union"] += int((vis | cam_cells).sum())
                t["cam"] += int(cam_cells.sum())
                t["model"] += int(vis.sum())
                t["obj_both"] += len(objs & cam_objects)
                t["obj_cam"] += len(cam_objects)
                t["obj_model"] += len(objs)
    if replica is not None:
        replica.close()
    rows = {}
    for name, t in totals.items():
        if not t["union"]:
            continue
        rows[name] = {
            "cell_iou": round(t["inter"] / t["union"], 4),
            "cells_seen_by_model_per_pose": round(t["model"] / poses_n, 1),
            "cells_seen_by_camera_per_pose": round(t["cam"] / poses_n, 1),
            "camera_objects_the_model_sees": round(t["obj_both"] / max(t["obj_cam"], 1), 4),
            "model_objects_the_camera_sees": round(t["obj_both"] / max(t["obj_model"], 1), 4),
        }
        print(name, json.dumps(rows[name]))
    out = RESULTS / "visibility-check.json"
    out.write_text(json.dumps({"machine": machine(), "episodes": len(eps), "poses": poses_n,
                               "wall_seconds": round(time.perf_counter() - started, 1),
                               "command": f"python benchmarks/visibility_check.py --episodes {args.episodes}",
                               "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
