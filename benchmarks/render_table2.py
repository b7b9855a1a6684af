"""Table 2's sentences below its rows: PIP's margin over the best baseline, the baselines' time budget, and
the text row (imported by benchmarks/render_results.py)."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
BASELINE_LABELS = ("BC", "CQL", "TD3+BC", "IQL", "DT", "DP", "DD")


def baseline_margin(rows: dict) -> list[str]:
    """PIP's margin over the best Table 2 baseline measured, in executed SR and path F1, said plainly."""
    # the margin is taken on the reported episodes; the held-out phrasings' rows play other episodes
    base = {n: r for n, r in rows.items() if n.split(" (")[0] in BASELINE_LABELS and "held-out" not in n}
    if "PIP" not in rows or not base:
        return []
    pip = rows["PIP"]
    best_sr = max(base, key=lambda n: (base[n]["executed_sr"], base[n]["path_f1"]))
    best_f1 = max(base, key=lambda n: base[n]["path_f1"])
    d_sr = pip["executed_sr"] - base[best_sr]["executed_sr"]
    d_f1 = pip["path_f1"] - base[best_f1]["path_f1"]
    def said(d: float, metric: str) -> str:
        return (f"a baseline matches PIP in {metric}" if abs(d) <= 1.0 else
                f"PIP is ahead in {metric}" if d > 0 else f"a baseline is ahead of PIP in {metric}")

    verdict = f"{said(d_sr, 'SR')}, {said(d_f1, 'path F1')}"
    return ["", f"PIP's margin over the best of the {len(base)} baseline rows measured here: "
            f"**{d_sr:+.1f} pp executed SR** (PIP {pip['executed_sr']:.1f} against {best_sr} "
            f"{base[best_sr]['executed_sr']:.1f}) and **{d_f1:+.1f} path F1** (PIP {pip['path_f1']:.1f} against "
            f"{best_f1} {base[best_f1]['path_f1']:.1f}): {verdict} (within 1 pp counts as a match).", "",
            "Baseline rows: each trained by `film-pip train configs/<baseline>-<setting>.yaml` (the \"paper\" "
            "size with `planner.size=paper`) within 30 minutes on the 2 cores (its steps and minutes are in the "
            "commands below); the step budgets and sizes were fixed before any reported episode was played, the "
            "learning curves ran on 128 episodes of seed 10001, never reported. TD3+BC and IQL act in a 2-D "
            "continuous direction, decoded to the nearest of the four moves. Refused moves: a policy's move into "
            "a known obstacle, refused by the runner; it ends the episode (unsuccessful)."] + alone_timings() + \
        language_rows(rows)


# the shipped runs whose listed minutes passed 30 ran beside other jobs; each config was timed again alone
ALONE = {"dt-mo1g-timing": "DT (strong), MO1G", "iql-p-mo2g-timing": "IQL (strong), P-MO2G"}


def alone_timings() -> list[str]:
    said = []
    for log, row in ALONE.items():
        path = RESULTS / "train-logs" / f"{log}.jsonl"
        if path.is_file():
            last = [json.loads(line) for line in path.read_text().splitlines() if '"step"' in line][-1]
            step = last.get("step") or last["eval"]["step"]
            wall = last.get("wall_seconds") or last["eval"]["wall_seconds"]
            said.append(f"{row} {step} steps in {wall / 60:.1f} min (`{path.relative_to(ROOT)}`)")
    if not said:
        return []
    return ["", "Rows whose training minutes below pass 30 were trained beside other jobs on the 2 cores; the same "
            "configs timed alone: " + "; ".join(said) + "."]


def language_rows(rows: dict) -> list[str]:
    """The text row said plainly: what language costs a baseline that reads it through PIP's frozen encoder."""
    names = ["PIP (held-out phrasings)", "BC (strong), text, held-out phrasings", "BC (strong), held-out phrasings"]
    if "BC (strong), text" not in rows or not all(n in rows for n in names):
        return []
    sr = {n: rows[n]["executed_sr"] for n in ["PIP", "BC (strong), text", "BC (strong)", *names]}
    return ["", "The text row: the strong BC given the instruction as the sentence embedding of PIP's frozen "
            "MiniLM (`planner.instruction=text`) instead of the named objects' ids, trained on the same "
            f"states and phrasings. Executed SR on these episodes: BC text {sr['BC (strong), text']:.1f}, BC ids "
            f"{sr['BC (strong)']:.1f}, PIP {sr['PIP']:.1f}; on the held-out phrasings (other episodes, phrasings "
            f"never trained on): BC text {sr[names[1]]:.1f}, BC ids (reads no words) {sr[names[2]]:.1f}, PIP "
            f"{sr[names[0]]:.1f}."] + seed_rows(rows)


def seed_rows(rows: dict) -> list[str]:
    """The second draw of each BC, where it was measured: the text row's lead against the spread of draws."""
    pairs = [("BC (strong), text, seed 1", "BC (strong), text"), ("BC (strong), seed 1", "BC (strong)")]
    found = [(a, b) for a, b in pairs if a in rows]
    if not found:
        return []
    said = "; ".join(f"{b} {rows[b]['executed_sr']:.1f} (seed 0) and {rows[a]['executed_sr']:.1f} (seed 1)"
                     for a, b in found)
    return [f"Two draws (`train.seed=1`, the same config): {said}."]
