"""Regenerates tests/data/recordings/golden.json: for each shipped recording, the cell counts of its
map (replay detector, sensor depth) and the actions of the FMM backend on it.

The recordings themselves come from (needs the ALFRED data; README, "ALFRED data"):

    film-pip record --split valid_unseen --n 8 --max-actions 20 --seed 0 --out tests/data/recordings
    python tests/data/make_replica_golden.py
"""

import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from adapters.replica.world import ReplicaWorld, ReplicaWorldConfig  # noqa: E402
from film_pip.planners import build_planner  # noqa: E402

OUT = ROOT / "tests" / "data" / "recordings" / "golden.json"

if __name__ == "__main__":
    world = ReplicaWorld(ReplicaWorldConfig(recordings=str(OUT.parent), gif=False))
    with tempfile.TemporaryDirectory() as tmp:
        world.run(build_planner({"type": "fmm"}), tmp, progress=False)
        rows = [json.loads(line) for line in (Path(tmp) / "results.jsonl").read_text().splitlines()]
    golden = {r["id"]: {"map_cells": r["map_cells"], "fmm_actions": r["actions"]} for r in rows}
    OUT.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
    print(f"wrote {OUT} ({len(golden)} recordings)")
