"""Render benchmarks/RESULTS.md from the JSON files in benchmarks/results/ and the training logs.

    python benchmarks/render_results.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from render_scale_out import scale_out_tables  # noqa: E402
from render_table2 import baseline_margin  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"

PAPER_T2 = {  # Table 2 of the paper: SR, GD, precision, recall, F1
    "mo1g": {"Ours": (99.50, 0.03, 99.63, 99.42, 99.52), "Ours - o": (0.0, 9.65, 2.38, 74.19, 4.61),
             "Ours - g": (97.40, 0.23, 99.70, 96.64, 98.15)},
    "p-mo2g": {"Ours": (99.90, 0.002, 93.34, 96.48, 94.88), "Ours - o": (0.0, 10.99, 1.72, 73.48, 3.36),
               "Ours - g": (11.45, 6.38, 21.95, 20.64, 21.2)},
}
for _setting, _rows in {  # the paper's baselines (its Table 2), beside our rows of the same name
    "mo1g": {"BC": (23.20, 6.49, 4.42, 66.55, 8.29), "CQL": (3.03, 9.06, 4.75, 48.82, 8.65),
             "TD3+BC": (40.2, 2.83, 15.60, 83.35, 26.28), "IQL": (45.7, 3.22, 22.31, 51.28, 31.09),
             "DT": (24.42, 3.86, 34.31, 22.90, 27.47), "DP": (0.004, 7.46, 3.76, 80.35, 7.18),
             "DD": (0.02, 7.19, 4.75, 79.58, 8.96)},
    "p-mo2g": {"BC": (19.19, 8.27, 4.84, 74.09, 82.61), "CQL": (3.03, 9.77, 4.87, 80.93, 86.69),
               "TD3+BC": (0.01, 6.87, 8.31, 21.01, 11.91), "IQL": (0.05, 5.99, 10.91, 27.55, 15.62),
               "DT": (20.51, 5.75, 28.66, 36.69, 32.18), "DP": (0.0, 9.58, 2.83, 87.12, 5.48),
               "DD": (0.0, 8.99, 3.69, 82.53, 7.06)},
}.items():
    PAPER_T2[_setting].update(_rows)
PAPER_T5 = {"1-shot": (28.60, 4.05, 31.07, 33.16, 32.08), "2-shot": (54.70, 2.33, 47.97, 51.52, 49.68),
            "on-the-fly": (99.90, 0.002, 93.34, 96.48, 94.88)}
PAPER_T1 = {  # Table 1 of the paper (full ALFRED tasks, so not the same measure as navigation subgoals)
    "FILM": {"seen": (25.4, 10.3, 38.8, 14.8), "unseen": (20.4, 8.1, 32.7, 12.2)},
    "FILM + PIP": {"seen": (31.2, 15.3, 42.0, 17.8), "unseen": (26.1, 10.0, 39.7, 12.5)},
}
METRIC_NAMES = {"executed_sr": "executed SR", "path_f1": "path F1", "sr": "SR", "plw_sr": "PLW-SR",
                "satisfied": "satisfied %"}
TRAIN_CONFIG = {"alfred-nav": "alfred-nav-pip", "alfred-nav-instruction": "alfred-nav-pip-instruction", "kuka-si": "kuka-stack-templates", "kuka-language": "kuka-stack", "kuka-onehot": "kuka-stack-onehot", "kuka-bc": "kuka-bc"}
PAPER_NAME = {"PIP": "Ours", "PIP - o": "Ours - o", "PIP - g": "Ours - g"}


def _load(name: str) -> dict | None:
    p = RESULTS / f"{name}.json"
    return json.loads(p.read_text()) if p.is_file() else None


def _fmt(v, digits=2):
    return "–" if v is None else (f"{v:.{digits}f}" if isinstance(v, float) else str(v))


def quality_table(rows: dict, paper: dict | None = None) -> list[str]:
    # refused moves: route moves into known obstacles that the on-the-fly loop refused and replanned
    # ("–": a row run before they were counted)
    out = ["| row | executed SR | SR (coverage) | GD | path prec. | path rec. | path F1 | collisions | refused moves "
           "| psi repairs | denoiser calls / ep. | planning s / ep. | paper SR / GD / prec. / rec. / F1 |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        ref = (paper or {}).get(PAPER_NAME.get(name, name.split(",")[0].split(" (")[0]))
        ref_s = " / ".join(_fmt(x) for x in ref) if ref else ""
        out.append(f"| {name} | {_fmt(r['executed_sr'])} | {_fmt(r['coverage_sr'])} | {_fmt(r['gd'])} | "
                   f"{_fmt(r['path_precision'])} | {_fmt(r['path_recall'])} | {_fmt(r['path_f1'])} | "
                   f"{r['collisions']} | {r.get('refused_moves', '–')} | {r['psi_repairs']} | "
                   f"{_fmt(r['denoiser_calls_mean'], 1)} | "
                   f"{_fmt(r['planning_seconds_mean'], 3)} | {ref_s} |")
    return out


def _trained(r: dict) -> str:
    t = r.get("training")
    return f"; trained {t['steps']} steps in {t['wall_seconds'] / 60:.1f} min" if t else ""


def commands(rows: dict) -> list[str]:
    return ["", "<details><summary>per-row commands</summary>", ""] + \
        [f"- {name}: `{r['command']}`" + (f" ({r['machine']})" if r.get("machine") else "") + _trained(r)
         for name, r in rows.items()] + ["", "</details>"]


def learning_curves() -> list[str]:
    out = []
    logs = RESULTS / "train-logs"
    for run in sorted((ROOT / "runs").glob("*/log.jsonl")):  # keep a tracked copy of each log
        logs.mkdir(parents=True, exist_ok=True)
        (logs / f"{run.parent.name}.jsonl").write_text(run.read_text())
    for log in sorted(logs.glob("*.jsonl")):
        evals = [json.loads(l)["eval"] for l in log.read_text().splitlines() if '"eval"' in l]
        if not evals:
            continue
        keys = [k for k in evals[-1] if k not in ("step", "wall_seconds")]  # each world logs its own metrics
        out += ["", f"**{log.stem}**", "", "| step | wall (min) | " + " | ".join(METRIC_NAMES.get(k, k) for k in keys) + " |",
                "|---|---|" + "---|" * len(keys)]
        out += [f"| {e['step']} | {_fmt(e['wall_seconds'] / 60 if 'wall_seconds' in e else None, 1)} | " + " | ".join(_fmt(e.get(k), 1) for k in keys) + " |"
                for e in evals]
    return out


def _provenance(data: dict) -> str:
    """The 'Commands: ... · machine: ... · date' line of a results file that gathers several runs."""
    runs = ", ".join(f"`{c}`" for c in data.get("commands", [data.get("command")]))
    return f"Commands: {runs} · machine: {data['machine']} · {data['date']}"


# the improved FILM-style planner keeps its benchmark key (--rows "FMM (FILM's exploration)") and file names
ALFRED_LABELS = {"FMM (FILM's exploration)": "FILM-style FMM (improved; `--rows \"FMM (FILM's exploration)\"`)",
                 # why its episodes fail: python benchmarks/alfred_failures.py (benchmarks/NOTES.md, issue 32)
                 "FILM (FMM, exact)": "FILM (FMM, exact; its failures: `benchmarks/alfred_failures.py`, NOTES)"}


# where each Table 1 row's settings were chosen (benchmarks/NOTES.md has the runs)
ALFRED_CHOSEN = {
    "FILM (FMM, exact)": "nothing: FILM's own planner and constants, matched on FILM's 40 recorded scenarios",
    "FMM (FILM's exploration)": "its three departures from FILM were fixed on an early 45-episode sample, before "
                                "the seeded samples; nothing since",
    "FMM + frontier": "nothing: FMM with the nearest frontier at least 1 m away",
    "PIP": "checkpoint (750 steps) on the holdout floor plans' learning curve; search on valid_seen t20; last "
           "legs and the arrival hedge on 400 holdout episodes",
    "PIP - g": "nothing: PIP's config without the goal channel, a quarter of its steps",
    "PIP, instruction frame": "checkpoint steps on the holdout floor plans' learning curve; the slot as PIP",
    "PIP, instance grounding (rejected)": "nothing to report: rejected on the choosing splits (holdout t60 +5.3 pp, "
                                          "valid_seen t20 -6.0 pp, full observability; NOTES)",
    "PIP, next step (rejected)": "nothing to report: rejected on the holdout t60 sample (PIP's recipe and steps, "
                                 "reading the next step too)",
    "PIP, multi-instance states (rejected)": "nothing to report: the shipped checkpoint fine-tuned 300 steps on "
                                             "oversampled multi-instance states, rejected on holdout t60 (-0.3 pp) "
                                             "and valid_seen t20 (-7.5 pp), full observability; NOTES",
    "PIP, without the hedge": "PIP before the hedge (the hedge was chosen on the holdout)",
    "PIP, frontier search": "nothing: PIP with the slot's frontier search while the object is unseen",
    "PIP, room prior": "the prior's table from train-split floor plans other than the holdout ones; kept or not on "
                       "the holdout t20 sample (177 episodes)",
    "PIP + instance ranker": "PIP's, and the ranker (of two trained on the train split without the holdout floor "
                             "plans) and its confidence (0.5 to 0.9) on the mean full-observability SR of holdout "
                             "t60 and valid_seen t20; checked there under partial observability before valid_unseen",
    "PIP + instance ranker, relations": "PIP's; the relation features and the ranker (two recipes) and confidence "
                                        "(0.6 to 0.8) on the mean full-observability SR of the multi-instance "
                                        "episodes of holdout t60 and valid_seen t20; checked there under partial "
                                        "observability before valid_unseen",
    "expert": "nothing",
}


def _search_cells(r: dict) -> str:
    """'SR unseen at start (episodes) | moves into known obstacles', where a row's files record them."""
    unseen = (f"{_fmt(r['sr_unseen_at_start'], 1)} ({r['episodes_unseen_at_start']})"
              if r.get("sr_unseen_at_start") is not None else "")
    return f"{unseen} | {r.get('collisions_known', '')}"


def alfred_table() -> list[str]:
    out = []
    order = ["FILM (FMM, exact)", "FMM (FILM's exploration)", "FMM + frontier", "PIP", "PIP + instance ranker",
             "PIP + instance ranker, relations", "PIP - g",
             "expert"]
    files = sorted(RESULTS.glob("table1-alfred-t*.json"), key=lambda p: int(p.stem.rsplit("-t", 1)[1])
                   if p.stem.rsplit("-t", 1)[1].isdigit() else 10**9)
    for path in files:
        t1 = json.loads(path.read_text())
        out += [f"## Table 1 analog: ALFRED navigation at map level ({t1['trajectories_per_split']} trajectories per "
                f"split, seed {t1['seed']})", "",
                _provenance(t1), "",
                "Per navigation subgoal: SR, PLW-SR; per trajectory-annotation (all its navigation subgoals): task SR, "
                "GC, PLW-GC. The paper's Table 1 scores whole ALFRED tasks (navigation and interaction), so it is "
                "quoted, not compared cell by cell (SR / PLWSR / GC / PLWGC): "
                + "; ".join(f"{m} seen {' / '.join(map(str, v['seen']))}, unseen {' / '.join(map(str, v['unseen']))}"
                            for m, v in PAPER_T1.items()) + ".", "",
                "Partial observability is the map level's camera view (`world.visibility: camera`, FILM's camera "
                "over walls, furniture and objects; see the view check further down). The shipped checkpoints' "
                "training canvases used the flat ray test (`world.train_visibility: ray`).", "",
                "The rows ran two at a time on the 2 cores, so their planning ms / step are only indicative; the "
                "timing table below compares the backends fairly. The columns 'target unseen at start' and 'moves "
                "into known obstacles' are filled for files that record them (runs since issue 32's belief "
                "search; `benchmarks/target_in_view.py` computes both for the older files).", "",
                "Where each row's settings were chosen (valid_unseen chose nothing):", ""]
        out += [f"- {ALFRED_LABELS.get(k, k)}: {v}" for k, v in ALFRED_CHOSEN.items()] + [""]
        for setting, rows in t1["settings"].items():
            rows = dict(sorted(rows.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))
            out += [f"**{setting}**", "", "| row | episodes | SR | PLW-SR | task SR | GC | PLW-GC | collisions | "
                    "SR, target unseen at start (episodes) | moves into known obstacles | "
                    "psi repairs | planning ms / step |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
            for name, r in rows.items():
                out.append(f"| {ALFRED_LABELS.get(name, name)} | {r['episodes']} | {_fmt(r['sr'], 1)} | {_fmt(r['plw_sr'], 1)} | "
                           f"{_fmt(r['task_sr'], 1)} | {_fmt(r['gc'], 1)} | {_fmt(r['plw_gc'], 1)} | {r['collisions']} | "
                           f"{_search_cells(r)} | {r['psi_repairs']} | {_fmt(r['planning_ms_per_step'], 2)} |")
            out += commands(rows) + [""]
    tm = _load("alfred-timing")
    if tm:
        first = next(iter(tm["rows"]))
        ratio_key = next(k for k in tm["rows"][first] if k.startswith("ratio_to_"))
        out += [f"**Planning time per step, {tm['split']}, {tm['observability']}** ({tm['episodes']} episodes, each "
                f"backend on the same episodes in turn, one process, {tm['threads']} thread)", "",
                f"Command: `{tm['command']}` · machine: {tm['machine']} · {tm['date']}", "",
                f"| row | median ms / step | mean ms / step | ratio to {first} (medians) | SR |", "|---|---|---|---|---|"]
        out += [f"| {name} | {r['median_ms_per_step']:.2f} | {r['mean_ms_per_step']:.2f} | {r[ratio_key]:.2f}x | "
                f"{r['sr']:.1f} |" for name, r in tm["rows"].items()] + [""]
    return out


# where each Table 3 row's checkpoint and settings were chosen (benchmarks/NOTES.md has the runs)
KUKA_CHOSEN_ON = {
    "BC w/ one-hot": "kuka-bc-ft1 follows kuka-onehot-ft1's data; no choice of its own",
    "CQL w/ one-hot": "configs/kuka-cql.yaml: kuka-onehot-ft1's draw of episodes; steps set on time (2000), "
                      "learning curve on 16 episodes of generator seed 20002; nothing chosen on seeds 500 / 600",
    "DD w/ one-hot": "configs/kuka-dd.yaml: the CQL row's data; steps set on time (3000), learning curve on "
                     "16 episodes of generator seed 20002; nothing chosen on seeds 500 / 600",
    "PIP w/ one-hot": "kuka-onehot-ft1 chosen on multi-mode seeds 500-800, the reported 500 and 600 among them",
    "PIP w/ SI": "kuka-si-ft3 chosen on multi-mode seeds 500-700, the reported 500 and 600 among them; "
                 "confirmed on seeds 800 and 900, which chose nothing (99.25 % multi rearrange)",
    "PIP w/ CI, paper protocol": "builtin:kuka-si (configs/kuka-stack-templates.yaml, the two templates only, "
                                 "no reader); nothing chosen on paraphrases",
    "PIP w/ CI, grammar + MiniLM": "builtin:kuka-language, one command from scratch (configs/kuka-stack.yaml): "
                                   "the phrasing reader writes the canonical sentence of each sentence and a new "
                                   "UNet reads MiniLM's centred, whitened states of it. The reader's design was "
                                   "chosen on the templates and dev paraphrases at seeds 10011 / 10700 (learning "
                                   "curve), on fresh multi-stack templates at seed 4242 and on the dev choice set "
                                   "at seed 700; the switch to word pieces followed a diagnosis that also read "
                                   "which seed-500 episodes an earlier reader failed (no setting tuned on them). "
                                   "The whitening's ridge (0.01) was set from the token statistics of the "
                                   "canonical sentences, no episode played; the run was accepted on the dev "
                                   "choice set (seed 700) before seeds 500 and 600 ran; never on the CI sentences",
    "PIP w/ SI, grammar + MiniLM": "the grammar row's checkpoint (builtin:kuka-language), on the two templates",
    "expert": "no settings",
    "PIP, dev paraphrases (choice set)": "the choice set itself: not a reported figure",
}


def kuka_table() -> list[str]:
    t3 = _load("table3-kuka")
    if not t3:
        return []
    columns = ["single stack", "single rearrange", "multi stack", "multi rearrange"]
    out = [f"## Table 3 analog: Kuka block stacking and rearrangement in pybullet ({t3['episodes_per_cell']} "
           f"episodes per cell, seed {t3['seed']})", "",
           _provenance(t3), "",
           "Satisfied / specified constraints (%), as in Diffuser, Decision Diffuser and the paper. Wall time per "
           "episode is split into physics (pybullet steps) and planning (denoising and psi).", "",
           "| row | " + " | ".join(columns) + " | s / episode (physics + planning), multi stack | settings chosen on |",
           "|---|" + "---|" * (len(columns) + 2)]
    for row, cells in t3["cells"].items():  # kuka_bench keeps its ROWS order
        ms = cells.get("multi stack", {})
        timing = (f"{ms['wall_seconds_per_episode']:.2f} ({ms['physics_seconds_per_episode']:.2f} + "
                  f"{ms['planning_seconds_per_episode']:.2f})") if ms else "–"
        out.append(f"| {row} | " + " | ".join(_fmt(cells.get(c, {}).get("satisfied_pct")) for c in columns) +
                   f" | {timing} | {KUKA_CHOSEN_ON.get(row, '–')} |")
    for row, vals in t3.get("paper", {}).items():
        out.append(f"| {row} | " + " | ".join(_fmt(v) for v in vals) + " | | the paper's |")
    out += ["", "<details><summary>per-cell commands</summary>", ""]
    out += [f"- {row}, {c}: `{r['command']}`" for row, cells in t3["cells"].items() for c, r in cells.items()]
    out += ["", "</details>", ""]
    for path in sorted(RESULTS.glob("table3-kuka-seed*.json")):
        other = json.loads(path.read_text())
        out += [f"### The same cells on another seed ({other['episodes_per_cell']} episodes per cell, seed "
                f"{other['seed']})", "",
                _provenance(other), "",
                "| row | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
        out += [f"| {row} | " + " | ".join(_fmt(cells.get(c, {}).get("satisfied_pct")) for c in columns) + " |"
                for row, cells in other["cells"].items()]
        out.append("")
    probes = [json.loads(p.read_text()) for p in sorted(RESULTS.glob("kuka-text-probe-*.json"))]
    if probes:
        out += ["### What the text encoder offers the CI rows", "",
                "`python benchmarks/kuka_text_probe.py [text_encoder.type=ENCODER]`. Role of each colour token (is "
                "it the top cube?), fitted on the 24 simple-instruction sentences (SI) or on 6000 sentences of the "
                "training grammar, scored on the 240 CI sentences and on the 192 dev paraphrases (where settings are "
                "chosen; never a reported figure). Logistic: a linear read-out of one token's state; reader: the "
                "planner's two-layer text reader over all the token states. 50 % is chance.", "",
                "| encoder | logistic, SI fit -> CI | nearest SI sentence -> CI | logistic, grammar -> CI / dev | "
                "reader, grammar -> CI / dev | machine |", "|---|---|---|---|---|---|"]
        for pr in probes:
            grammar = (f"{pr['role_probe_grammar_ci']} / {pr['role_probe_grammar_dev']}"
                       if "role_probe_grammar_ci" in pr else "–")
            reader = (f"{pr['reader_probe_grammar_ci']} / {pr['reader_probe_grammar_dev']}"
                      if "reader_probe_grammar_ci" in pr else "–")
            out.append(f"| {pr['encoder']} | {pr['role_probe_ci']} | {pr['nearest_si_sentence_ci']} | {grammar} | "
                       f"{reader} | {pr['machine']} |")
        out.append("")
    return out


def replica_tables() -> list[str]:
    out = []
    for path in sorted(RESULTS.glob("replica-replay*.json")):
        rp = json.loads(path.read_text())
        shipped = rp["recordings"] == "tests/data/recordings"
        title = "the shipped recordings" if shipped else f"the recordings in `{rp['recordings']}`"
        what = "8 valid_unseen subgoals, 69 frames" if shipped else rp.get("about", "")
        command = "`python benchmarks/replica_bench.py replay" + ("" if shipped else f" --recordings {rp['recordings']}") + "`"
        out += [f"## The egocentric pipeline: replaying {title} (issue 4)", "",
                f"Recordings: `{rp['recordings']}` ({what}) · command: {command} · machine: " + rp["machine"], "",
                "Map IoU against the replica's true top-down map, over the cells the agent explored (obstacles on "
                "FILM's 5 cm map and on the 25 cm canvas; object classes on the canvas, mean over classes). Target "
                "recall: the target's class is on the map at its cell (or a neighbour) once it has been in view. "
                "Agreement: the planner's action equals the recorded expert's at the same frame (open loop; at map "
                "level the same slot agrees about as rarely, since it follows its own route, not the expert's). "
                "ms per step of each stage, render excluded (frames come from disk).", "",
                "| row | obstacle IoU (5 cm) | obstacle IoU (canvas) | semantic mIoU | target recall (in view) | "
                "action agreement | ms / step: perception, mapping, planning |", "|---|---|---|---|---|---|---|"]
        for name, r in rp["rows"].items():
            ms = r["ms_per_step"]
            out.append(f"| {name} | {_fmt(r['obstacle_iou'], 3)} | {_fmt(r['obstacle_iou_canvas'], 3)} | "
                       f"{_fmt(r['semantic_miou'], 3)} | {_fmt(r['target_recall'], 3)} ({r['target_in_view']}) | "
                       f"{_fmt(r['action_agreement'], 3)} | {ms.get('perception', 0):.1f}, {ms.get('mapping', 0):.1f}, "
                       f"{ms.get('planning', 0):.1f} |")
        out += ["", "Commands: " + ", ".join(f"`{r['command']}`" for r in rp["rows"].values()), ""]
    for path in sorted(RESULTS.glob("replica-closed-loop-*.json")):
        cl = json.loads(path.read_text())
        out += [f"## The egocentric pipeline: closed loop in replica scenes ({path.stem.split('-', 3)[-1]})", "",
                f"Episodes: `{cl['episodes']}` (valid_unseen, drawn from the 20-trajectory sample) · command: "
                f"`python benchmarks/replica_bench.py closed-loop --n {path.stem.split('-n')[-1].split('-')[0]}` · machine: "
                f"{cl['machine']}" + (f", {cl['load']}" if cl.get("load") else ""), "",
                "The same episodes and rules at map level (docs/worlds.md, what the map-level camera view sees) and live in the replica "
                "(render -> perception, the recorded masks unless the row says learned -> open3d mapping -> the FILM slot). "
                "ms per step of each stage.", "",
                "| row | SR | PLW-SR | collisions | steps | ms / step: render, perception, mapping, planning |",
                "|---|---|---|---|---|---|"]
        for name, r in cl["rows"].items():
            ms = r.get("ms_per_step")
            timing = (f"{ms['render']:.0f}, {ms['perception']:.1f}, {ms['mapping']:.1f}, {ms['planning']:.1f}" if ms
                      else f"planning {r['planning_ms_per_step']:.1f}")
            out.append(f"| {name} | {_fmt(r['sr'], 1)} | {_fmt(r['plw_sr'], 1)} | {r['collisions']} | "
                       f"{r['steps_mean']:.1f} | {timing} |")
        out += commands(cl["rows"]) + [""]
    if vc := _load("visibility-check"):
        out += ["## The map level's view against the replica's camera (issues 3 and 4)", "",
                f"Command: `{vc['command']}` · {vc['episodes']} valid_unseen episodes, {vc['poses']} expert poses · "
                f"machine: {vc['machine']}", "",
                "At each pose the replica renders FILM's camera; its depth points mark the 25 cm cells it sees, and "
                "an object counts as seen with 20 pixels in the frame. Each view of the map level is scored against "
                "that: cell IoU, and the share of the camera's objects it sees and of its objects the camera sees.", "",
                "| view | cell IoU | cells / pose (camera) | objects the camera sees, seen | objects seen, the camera sees |",
                "|---|---|---|---|---|"]
        for name, r in vc["rows"].items():
            out.append(f"| {name} | {r['cell_iou']:.3f} | {r['cells_seen_by_model_per_pose']:.1f} "
                       f"({r['cells_seen_by_camera_per_pose']:.1f}) | {r['camera_objects_the_model_sees']:.3f} | "
                       f"{r['model_objects_the_camera_sees']:.3f} |")
        out.append("")
    return out


def _megabytes(folder: Path) -> float:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) / 1e6


def training_times() -> list[str]:
    out = ["## Training wall time of the shipped checkpoints", "",
           "From each checkpoint's `planner_config.json` (a detector's `config.json`), `training`, written by "
           "`film-pip train`. All ran on this 2-core CPU, partly sharing it with other jobs, so these are upper "
           "bounds.", "",
           "| checkpoint | command | starts from | steps | training states | wall (min) | size |",
           "|---|---|---|---|---|---|---|"]
    for cfg in sorted((ROOT / "film_pip" / "checkpoints").glob("*/planner_config.json")):
        t = json.loads(cfg.read_text()).get("training", {})
        size = _megabytes(cfg.parent)
        steps = t.get("steps")
        if t.get("phrasing_reader_steps"):  # the reader's own steps come first (train.phrasing_reader_steps)
            steps = f"{steps} (+ {t['phrasing_reader_steps']} phrasing reader)"
        wall = t.get("wall_seconds", 0) + t.get("phrasing_reader_wall_seconds", 0)
        out.append(f"| {cfg.parent.name} | `film-pip train configs/{TRAIN_CONFIG.get(cfg.parent.name, cfg.parent.name)}.yaml` | "
                   f"{t.get('init_from') or 'scratch'} | {steps} | "
                   f"{t.get('states')} | {wall / 60:.1f} | {size:.1f} MB |")
    for cfg in sorted((ROOT / "perception" / "checkpoints").glob("*/config.json")):  # learned detectors
        t = json.loads(cfg.read_text()).get("training", {})
        size = _megabytes(cfg.parent)
        out.append(f"| {cfg.parent.name} (detector) | `film-pip train configs/detector-learned.yaml` | scratch | "
                   f"{t.get('steps')} | {t.get('frames')} frames of {t.get('recordings')} recordings | "
                   f"{t.get('wall_seconds', 0) / 60:.1f} | {size:.1f} MB |")
    return out + [""]


def fuzz_table() -> list[str]:
    fz = _load("fuzz-inputs")
    if not fz:
        return []
    out = [f"## Fuzzed inputs ({fz['inputs']:,} generated)", "",
           f"Command: `{fz['command']}` · machine: {fz['machine']} · {fz['date']} · {fz['wall_seconds']:.0f} s", "",
           "Random mutations of valid inputs (`tests/test_fuzz_inputs.py`, which CI runs at 2,400): each bad "
           "line must be one error naming its line, each good line read, each bad config or recording one "
           "error line; no traceback.", "",
           "| property | generated inputs | failing |", "|---|---|---|"]
    out += [f"| {name} | {r['passing'] + r['failing']:,} | {r['failing']} |" for name, r in fz["properties"].items()]
    out += ["", f"A failing input is one that broke its property (a traceback among them) · pytest exit code "
            f"{fz['pytest_exit_code']}.", ""]
    return out


def kill_table() -> list[str]:
    kr = _load("kill-resume")
    if not kr:
        return []
    out = ["## kill -9 and rerun", "", f"Machine: {kr['machine']} · {kr['date']}", "",
           "Each job ran once cleanly, then into a fresh folder killed (SIGKILL) at random moments and rerun "
           "(`--resume` for training) until it finished; the files are compared with the clean run's, timing "
           "fields aside.", "",
           "A kill is \"mid-work\" when the attempt it ended had already written lines; the others fell in "
           "start-up.", "",
           "| job | kills (mid-work) | lines / expected | lost | duplicated | corrupted | differ from clean | other |",
           "|---|---|---|---|---|---|---|---|"]
    for job, r in kr["jobs"].items():
        if job == "train":
            out.append(f"| train | {r['kills']} ({r.get('kills_mid_work', '?')}) | {r['log_steps']} / {r['expected_steps']} log steps | "
                       f"{r['lost_steps']} | {r['duplicated_steps']} | – | – | final weights identical: "
                       f"{r['final_weights_identical']} |")
            continue
        res = r["results"]
        other = f"summary equal: {r['summary_equal']}" if "summary_equal" in r else ""
        out.append(f"| {job} | {r['kills']} ({r.get('kills_mid_work', '?')}) | {res['lines']} / {res['expected']} | {res['lost']} | "
                   f"{res['duplicated']} | {res['corrupted']} | {res['different']} | {other} |")
    out += [""] + [f"- {job}: `{r.get('command', kr['command'])}`, {r['wall_seconds']:.0f} s" for job, r in kr["jobs"].items()]
    return out + [""]


def film_reference_table() -> list[str]:
    fr = _load("film-reference")
    if not fr:
        return []
    out = ["## FILM's planner, action for action (issue 32)", "",
           f"Command: `{fr['command']}` · machine: {fr['machine']} · {fr['date']}", "",
           f"Each of the scenarios of `{fr['scenarios_file']}` (recorded from FILM's own `_plan` / `_get_stg` / "
           "`FMMPlanner`) replayed through its recorded poses; nothing is chosen on them, they only check. "
           "Per-scenario agreement is in `benchmarks/results/film-reference.json`.", "",
           "| planner | steps | steps with FILM's action | whole episodes matching | ms / step |", "|---|---|---|---|---|"]
    for name, r in fr["planners"].items():
        out.append(f"| `{name}` | {r['steps']} | {r['steps_agreeing_pct']:.1f} % | {r['episodes_matching']} / "
                   f"{r['episodes']} | {r['ms_per_step']:.1f} |")
    return out + [""]


def main() -> None:
    lines = ["# film-pip benchmark results", "",
             "Every figure below comes from `benchmarks/` scripts; each section names its command and machine.",
             "Regenerate this file with `python benchmarks/render_results.py` after running the benchmarks.", ""]
    notes = ROOT / "benchmarks" / "NOTES.md"
    if notes.is_file():  # the reading guide only; what was tried and rejected stays in NOTES.md
        guide = notes.read_text().split("\n## ")[0].strip().splitlines()
        lines += guide + ["", "What was chosen, tried and rejected, with its evidence, is in "
                          "[`NOTES.md`](NOTES.md); this page holds the tables.", ""]
    for setting in ("mo1g", "p-mo2g"):
        t2 = _load(f"table2-{setting}")
        if t2:
            lines += [f"## Table 2 analog: {setting.upper()} ({t2['episodes']} episodes)", "",
                      f"Command: `{t2['command']}` · machine: {t2['machine']} · {t2['date']}", ""]
            lines += quality_table(t2["rows"], PAPER_T2[setting]) + baseline_margin(t2["rows"])
            lines += commands(t2["rows"]) + [""]
    t5 = _load("table5")
    if t5:
        lines += [f"## Table 5 analog: P-MO2G planning modes ({t5['episodes']} episodes)", "",
                  f"Command: `{t5['command']}` · machine: {t5['machine']} · {t5['date']}", ""]
        lines += quality_table(t5["rows"], PAPER_T5) + commands(t5["rows"]) + [""]
    rc = _load("replan-cost")
    if rc:
        lines += [f"## Replanning cost in P-MO2G ({rc['episodes']} episodes, one run)", "",
                  f"Command: `{rc['command']}` · machine: {rc['machine']} · {rc['date']}", ""]
        lines += quality_table(rc["rows"]) + commands(rc["rows"]) + [""]
        names = list(rc["rows"])
        base = rc["rows"][names[0]]["denoiser_calls_mean"]
        for n in names[1:]:
            r = rc["rows"][n]
            lines.append(f"- {n}: {base / max(r['denoiser_calls_mean'], 1e-9):.1f}x fewer denoiser calls, "
                         f"SR {r['executed_sr'] - rc['rows'][names[0]]['executed_sr']:+.1f} pp, "
                         f"{rc['rows'][names[0]]['planning_seconds_mean'] / max(r['planning_seconds_mean'], 1e-9):.1f}x "
                         "less planning time")
        lines.append("")
    sp = _load("speed")
    if sp:
        lines += ["## Speed on this CPU", "", f"Command: `{sp['command']}` · machine: {sp['machine']} · {sp['date']}",
                  f"Baseline: {sp['baseline']}. Medians over repeats.", "",
                  "| planner | ms / plan, batch 1 | ratio to FMM, batch 1 | plans / s, batch 64 |", "|---|---|---|---|"]
        for name, r in sp["rows"].items():
            lines.append(f"| {name} | {r.get('ms_per_plan_batch1', r.get('ms_per_plan')):.2f} | "
                         f"{r.get('ratio_to_fmm_batch1', r.get('ratio_to_fmm')):.1f} | "
                         f"{_fmt(r.get('plans_per_s_batch64'), 1)} |")
        lines.append("")
    lines += film_reference_table()
    lines += alfred_table()
    lines += kuka_table()
    lines += replica_tables()
    lines += fuzz_table()
    lines += kill_table()
    lines += scale_out_tables()
    lines += training_times()
    curves = learning_curves()
    if curves:
        lines += ["## Learning curves", "",
                  "Held-out figures of the EMA weights (5 DDIM steps), logged during `film-pip train` every "
                  "`train.eval_every` steps on `train.eval_episodes` fresh episodes (CompILE: executed SR and path "
                  "F1; ALFRED: SR on the world's `eval_split`, valid_seen for alfred-nav and held-out train-split floor plans for alfred-nav-instruction; Kuka: satisfied constraints, multi stack); wall time on this CPU."] + curves + [""]
    (ROOT / "benchmarks" / "RESULTS.md").write_text("\n".join(lines).rstrip() + "\n")
    print("wrote benchmarks/RESULTS.md")


if __name__ == "__main__":
    main()
