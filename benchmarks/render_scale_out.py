"""RESULTS.md's section for issue 34 (benchmarks/scale_out.py): sharded evaluation and two-process training."""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def _load(path: Path) -> dict:
    return json.loads(path.read_text())


def scale_out_tables() -> list[str]:
    evals = [_load(p) for p in sorted(RESULTS.glob("scale-out-eval-*.json"))]
    train = RESULTS / "scale-out-train.json"
    curve = RESULTS / "scale-out-curve.json"
    if not (evals or train.is_file() or curve.is_file()):
        return []
    out = ["## Scale out: sharded evaluation and two-process training (issue 34)", "",
           "Command: `python benchmarks/scale_out.py ...` (each row's own below). Wall times alternate one process "
           "and the sharded run on the same warm machine; nothing was chosen on these runs.", ""]
    if evals:
        out += ["| episodes file | config | episodes | workers | one process s (median / mean) | "
                "workers s (median / mean) | speed-up (median / mean) | identical to one process, timing aside |",
                "|---|---|---|---|---|---|---|---|"]
        for e in evals:
            one, many, up = e["one_process_seconds"], e["workers_seconds"], e["speedup"]
            out.append(f"| `{e['episodes_file']}` | `{e['config']}` {' '.join(e['overrides'])} | {e['episodes']} | "
                       f"{e['workers']} | {one['median']:.1f} / {one['mean']:.1f} | {many['median']:.1f} / "
                       f"{many['mean']:.1f} | {up['median']:.2f}x / {up['mean']:.2f}x | "
                       f"{'yes' if e['all_identical'] else 'NO'} ({len(e['identical_to_one_process_untimed'])} files) |")
        out += [""] + [f"- `{e['command']}` ({e['machine']}, {e['date']}); results: `{e['results_file']}`"
                       for e in evals] + [""]
    if train.is_file():
        t = _load(train)
        out += [f"Training, `{t['config']}`, {t['steps']} steps at effective batch {t['effective_batch']} "
                f"(`{t['command']}`, {t['machine']}, {t['date']}): one process "
                f"{t['one_process']['seconds_per_step']['median']:.3f} s per step (median; mean "
                f"{t['one_process']['seconds_per_step']['mean']:.3f}), two processes of batch "
                f"{t['two_processes']['batch_each']} {t['two_processes']['seconds_per_effective_step']['median']:.3f} s "
                f"per effective step (mean {t['two_processes']['seconds_per_effective_step']['mean']:.3f}): "
                f"{t['two_over_one_median']:.2f}x the one-process time (median; mean {t['two_over_one_mean']:.2f}x).", ""]
    if curve.is_file():
        c = _load(curve)
        out += [f"Learning curves (`{c['command']}`): `{c['one_process_log']}` against `{c['two_process_log']}`, "
                "mean loss over windows of 250 steps; noise = the two runs' spread inside the window.", "",
                "| steps | one process | two processes | difference | noise | within noise |", "|---|---|---|---|---|---|"]
        for w in c["windows"]:
            out.append(f"| {w['steps'][0]}-{w['steps'][1]} | {w['one_mean']:.4f} | {w['two_mean']:.4f} | "
                       f"{w['difference']:+.4f} | {w['noise']:.4f} | {'yes' if w['within_noise'] else 'no'} |")
        ev1, ev2 = c["evals_one"], c["evals_two"]
        out += ["", "Held-out executed SR during training (128 episodes): " + "; ".join(
            f"step {s}: {ev1[s].get('executed_sr')} / {ev2[s].get('executed_sr')}" for s in ev1 if s in ev2) +
            " (one process / two).", ""]
    two = RESULTS / "runs" / "scale-out-mo1g-2proc-checkpoint.summary.json"
    one = RESULTS / "runs" / "scale-out-mo1g.jsonl"
    if two.is_file() and one.is_file():
        s = _load(two)
        rows = [json.loads(line) for line in one.read_text().splitlines() if line.strip()]
        out += [f"The two-process checkpoint on the {s['episodes']} episodes of "
                "`benchmarks/episodes/mo1g-canonical-n1000-seed100.jsonl`: executed SR "
                f"{s['executed_sr']:.1f} %, path F1 {s['path_f1']:.2f} "
                "(`benchmarks/results/runs/scale-out-mo1g-2proc-checkpoint.jsonl`); the shipped one-process "
                f"checkpoint on the same episodes: {100 * sum(r['success'] for r in rows) / len(rows):.1f} %.", ""]
    return out
