"""The ALFRED navigation summary (docs/worlds.md's metrics), over a result file and its metrics file."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path


def summarize(results: Path, metrics: Path) -> dict:
    """SR and PLW-SR per episode; task SR, GC and PLW-GC over each trajectory-annotation's subgoals."""
    res = {r["id"]: r for r in map(json.loads, results.read_text().splitlines()) if r}
    side = {m["id"]: m for m in map(json.loads, metrics.read_text().splitlines()) if m} if metrics.is_file() else {}
    if not res:
        return {"episodes": 0}
    n = len(res)
    plw, groups = 0.0, defaultdict(list)
    for rid, r in res.items():
        expert = side.get(rid, {}).get("expert_steps", r["steps"])
        weight = expert / max(expert, r["steps"], 1)
        plw += weight * r["success"]
        groups[rid.rsplit("/", 1)[0]].append((r["success"], expert, r["steps"]))
    task_sr = sum(all(s for s, _, _ in g) for g in groups.values()) / len(groups)
    gc = sum(sum(s for s, _, _ in g) / len(g) for g in groups.values()) / len(groups)
    plw_gc = sum(
        (sum(s for s, _, _ in g) / len(g)) * sum(e for _, e, _ in g) / max(sum(e for _, e, _ in g), sum(k for _, _, k in g))
        for g in groups.values()) / len(groups)
    mean = lambda key: sum(m.get(key, 0) for m in side.values()) / max(len(side), 1)  # noqa: E731
    steps = sum(r["steps"] for r in res.values())
    return {
        "episodes": n, "trajectories": len(groups),
        "sr": 100.0 * sum(r["success"] for r in res.values()) / n, "plw_sr": 100.0 * plw / n,
        "task_sr": 100.0 * task_sr, "gc": 100.0 * gc, "plw_gc": 100.0 * plw_gc,
        "collisions": sum(r["collisions"] for r in res.values()),
        "psi_repairs": int(sum(m.get("repairs", 0) for m in side.values())),
        **({"ranker_overrides": int(sum(m.get("ranker_overrides", 0) for m in side.values()))}
           if any("ranker_overrides" in m for m in side.values()) else {}),
        **({"collisions_known": sum(m["collisions_known"] for m in side.values() if "collisions_known" in m)}
           if any("collisions_known" in m for m in side.values()) else {}),
        "steps_mean": steps / n, "replans_mean": mean("replans"), "denoiser_calls_mean": mean("denoiser_calls"),
        "planning_ms_per_step": 1000.0 * sum(m.get("planning_seconds", 0.0) for m in side.values()) / max(steps, 1),
        **by_first_sight(res, side),
    }


def by_first_sight(res: dict, side: dict) -> dict:
    """SR split by whether the target was on the agent's map at the start (``first_seen_step`` 0), and
    how many episodes never saw it; over the episodes whose metrics line records it (older files do not)."""
    known = [rid for rid in res if "first_seen_step" in side.get(rid, {})]
    if not known:
        return {}
    unseen = [rid for rid in known if side[rid]["first_seen_step"] != 0]
    seen = [rid for rid in known if side[rid]["first_seen_step"] == 0]
    sr = lambda ids: 100.0 * sum(res[i]["success"] for i in ids) / len(ids) if ids else None  # noqa: E731
    return {"episodes_unseen_at_start": len(unseen), "sr_unseen_at_start": sr(unseen),
            "sr_seen_at_start": sr(seen),
            "never_seen": sum(side[rid]["first_seen_step"] is None for rid in known)}
