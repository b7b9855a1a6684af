"""CompILE benchmarks: the Table 2 and Table 5 analogs, held-out phrasings, and speed.

Each run writes its figures to ``benchmarks/results/<name>.json`` (with the command and machine);
``python benchmarks/render_results.py`` turns them into ``benchmarks/RESULTS.md``.

    python benchmarks/compile_bench.py table2 --setting mo1g --n 1000
    python benchmarks/compile_bench.py table5 --n 1000
    python benchmarks/compile_bench.py replan-cost --n 100
    python benchmarks/compile_bench.py speed
"""

from __future__ import annotations

import argparse
import json
import platform
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

from adapters.compile.world import CompileWorld
from film_pip.config import load_config
from film_pip.planners import build_planner
from film_pip.planners.base import checkpoint_folder

ROOT = Path(__file__).resolve().parent.parent

RESULTS = ROOT / "benchmarks" / "results"
EPISODES = ROOT / "benchmarks" / "episodes"
SEEDS = {"mo1g": 100, "p-mo2g": 200}
HELDOUT_SEEDS = {"mo1g": 101, "p-mo2g": 201}


def invocation() -> str:
    """This run's command line, quoted so that it can be pasted back (row names hold spaces)."""
    return f"python benchmarks/{Path(sys.argv[0]).name} {shlex.join(sys.argv[1:])}".rstrip()


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {torch.get_num_threads()} torch threads, torch {torch.__version__}, no GPU"


def episode_file(setting: str, n: int, phrasings: str = "canonical") -> Path:
    seed = (SEEDS if phrasings == "canonical" else HELDOUT_SEEDS)[setting]
    path = EPISODES / f"{setting}-{phrasings}-n{n}-seed{seed}.jsonl"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        cmd = ["film-pip", "episodes", "compile", "--setting", setting, "--n", str(n), "--seed", str(seed),
               "--phrasings", phrasings]
        path.write_text(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return path


def run_row(config: str, overrides: list[str], episodes: Path, tag: str) -> dict:
    cfg = load_config(ROOT / config, overrides)
    world = CompileWorld(cfg.world)
    planner = build_planner(cfg.planner)
    out = RESULTS / "runs" / f"{tag}.jsonl"
    out.parent.mkdir(parents=True, exist_ok=True)
    for suffix in (".jsonl", ".metrics.jsonl", ".summary.json"):
        out.with_name(tag + suffix).unlink(missing_ok=True)
    started = time.perf_counter()
    summary = world.evaluate(planner, world.read(episodes), cfg.onthefly, batch_size=cfg.eval.batch_size,
                             output=out, progress=True)
    summary["wall_seconds"] = round(time.perf_counter() - started, 1)
    summary["machine"] = machine()  # rows of one table come from several sessions' machines
    if cfg.planner.type in BASELINES.values():  # its training: steps, time, transitions (from the checkpoint)
        ckpt = cfg.planner.checkpoint
        folder = checkpoint_folder(ckpt if ckpt.startswith("builtin:") or Path(ckpt).is_absolute() else
                                   str(ROOT / ckpt), "baseline")
        meta = json.loads((folder / "planner_config.json").read_text())
        summary["training"] = meta.get("training", {})
    summary["command"] = (f"film-pip eval {config} {' '.join(overrides)} --episodes {episodes.relative_to(ROOT)} "
                          f"--output {tag}.jsonl").replace("  ", " ")
    print(tag, json.dumps({k: summary[k] for k in ("executed_sr", "coverage_sr", "path_f1", "collisions")}))
    return summary


def ordered(rows: dict, first) -> dict:
    """``rows`` with the names in ``first`` leading, in that order, and the rest as they were."""
    return {k: rows[k] for k in dict.fromkeys([*first, *rows]) if k in rows}


def save(name: str, payload: dict) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    payload = {"machine": machine(), "command": invocation(),
               "date": time.strftime("%Y-%m-%d"), **payload}
    (RESULTS / f"{name}.json").write_text(json.dumps(payload, indent=2))


ROWS = {
    "PIP": [],
    # the ablations belong to the recipe before the trail: its canvas and its cheapest-route psi
    "PIP - o": ["planner.checkpoint=runs/compile-{setting}-no-o/final", "world.mark_visited=false", "planner.psi_follow_paint=false"],
    "PIP - g": ["planner.checkpoint=runs/compile-{setting}-no-g/final", "world.mark_visited=false", "planner.psi_follow_paint=false"],
    "FMM": ["planner.type=fmm"],
    "oracle": ["planner.type=oracle"],
}
# the offline-RL baselines (issue 33): each has its own config, configs/<baseline>-<setting>.yaml; the
# "paper" size is trained by the same config with planner.size=paper into runs/<baseline>-<setting>-paper
BASELINES = {"BC": "bc", "CQL": "cql", "TD3+BC": "td3bc", "IQL": "iql", "DT": "dt", "DP": "dp", "DD": "dd"}
for _label, _kind in BASELINES.items():
    ROWS[f"{_label} (strong)"] = {"config": f"configs/{_kind}-{{setting}}.yaml", "overrides": []}
    ROWS[f"{_label} (paper)"] = {"config": f"configs/{_kind}-{{setting}}.yaml", "overrides": [
        "planner.size=paper", f"planner.checkpoint=runs/{_kind}-{{setting}}-paper/final"]}
# more draws of the strong DT, whose shipped MO1G run did not reproduce on another machine: the same
# config with train.seed=N, trained into runs/dt-<setting>-seed<N>
for _seed in (1, 2):
    ROWS[f"DT (strong), seed {_seed}"] = {"config": "configs/dt-{setting}.yaml", "overrides": [
        f"planner.checkpoint=runs/dt-{{setting}}-seed{_seed}/final"]}

# the text row (issue 33): the strong BC told the instruction as the frozen MiniLM's sentence embedding
# (planner.instruction=text), trained into runs/bc-<setting>-text; on the held-out phrasings beside the ids
# BC on the same episodes, which reads no words
_TEXT = ["planner.instruction=text", "planner.checkpoint=runs/bc-{setting}-text/final"]
ROWS["BC (strong), text"] = {"config": "configs/bc-{setting}.yaml", "overrides": _TEXT}
ROWS["BC (strong), text, held-out phrasings"] = {"config": "configs/bc-{setting}.yaml", "overrides": _TEXT,
                                                 "phrasings": "heldout"}
ROWS["BC (strong), held-out phrasings"] = {"config": "configs/bc-{setting}.yaml", "overrides": [],
                                           "phrasings": "heldout"}
# a second draw of each (train.seed=1), to tell the text row's lead over the ids from the spread of draws
ROWS["BC (strong), seed 1"] = {"config": "configs/bc-{setting}.yaml",
                               "overrides": ["planner.checkpoint=runs/bc-{setting}-seed1/final"]}
ROWS["BC (strong), text, seed 1"] = {"config": "configs/bc-{setting}.yaml", "overrides": [
    "planner.instruction=text", "planner.checkpoint=runs/bc-{setting}-text-seed1/final"]}


def table2(args) -> None:
    config = f"configs/compile-{args.setting}.yaml"
    eps = episode_file(args.setting, args.n)
    rows = {}
    for name, row in ROWS.items():
        if args.rows and name not in args.rows:
            continue
        row_config, overrides, row_eps = config, row, eps
        if isinstance(row, dict):  # a baseline with its own config
            row_config, overrides = row["config"].format(setting=args.setting), row["overrides"]
            if row.get("phrasings", "canonical") != "canonical":
                row_eps = episode_file(args.setting, args.n, row["phrasings"])
        overrides = [o.format(setting=args.setting) for o in overrides]
        ckpt = next((o.split("=", 1)[1] for o in overrides if o.startswith("planner.checkpoint=")), None)
        if ckpt is None and isinstance(row, dict):
            ckpt = load_config(ROOT / row_config).planner.checkpoint
        if ckpt and not ckpt.startswith("builtin:") and not (ROOT / ckpt / "planner_config.json").is_file():
            print(f"skipping {name}: no checkpoint at {ckpt}")
            continue
        tag = f"{args.setting}-" + name.replace(" ", "").replace("-", "minus").replace("+", "").replace(
            "(", "-").replace(")", "").replace(",", "-").lower()
        rows[name] = run_row(row_config, overrides + args.overrides, row_eps, tag)
    if not args.rows or "heldout" in args.rows:
        held = episode_file(args.setting, args.n, "heldout")
        rows["PIP (held-out phrasings)"] = run_row(config, args.overrides, held, f"{args.setting}-pip-heldout")
    name = f"table2-{args.setting}"
    old = json.loads((RESULTS / f"{name}.json").read_text())["rows"] if (RESULTS / f"{name}.json").is_file() else {}
    # the table's own rows first, then the rejected recipes
    merged = ordered({**old, **rows}, [*ROWS, "PIP (held-out phrasings)"])
    save(name, {"setting": args.setting, "episodes": args.n, "rows": merged})


def table5(args) -> None:
    config = "configs/compile-p-mo2g.yaml"
    eps = episode_file("p-mo2g", args.n)
    modes = {  # the shipped default (on the fly, replan on change, from noise) is Table 2's PIP row
        "1-shot": ["onthefly.shots=1"],
        "2-shot": ["onthefly.shots=2"],
        "on-the-fly": ["onthefly.replan_every=1", "onthefly.trigger=always"],
        "on-the-fly, replan on change": ["onthefly.trigger=changed"],  # the shipped config's rule
    }
    rows = {}
    for mode, overrides in modes.items():
        for start in ("noise", "warm"):
            tag = f"table5-{mode.split(',')[0]}{'-changed' if 'change' in mode else ''}-{start}"
            warm = ["planner.warm_start=" + ("true" if start == "warm" else "false")]
            rows[f"{mode}, from {start}"] = run_row(config, overrides + warm + args.overrides, eps, tag)
    save("table5", {"episodes": args.n, "rows": rows})


def replan_cost(args) -> None:
    """The paper's replanning (from noise, 100 steps, every step) against few-step warm starts."""
    config = "configs/compile-p-mo2g.yaml"
    eps = episode_file("p-mo2g", args.n)
    variants = {
        "paper: from noise, 100 steps, replan every step": [
            "planner.num_inference_steps=100", "planner.warm_start=false", "onthefly.replan_every=1",
            "onthefly.trigger=always"],
        "ours: warm start, 5 steps (2 run), replan on change": [
            "planner.num_inference_steps=5", "planner.warm_start=true", "onthefly.trigger=changed"],
        "ours: warm start, 5 steps (2 run), replan every step": [
            "planner.num_inference_steps=5", "planner.warm_start=true", "onthefly.replan_every=1",
            "onthefly.trigger=always"],
    }
    rows = {name: run_row(config, o + args.overrides, eps, f"replan-{i}") for i, (name, o) in enumerate(variants.items())}
    save("replan-cost", {"episodes": args.n, "rows": rows})


def speed(args) -> None:
    """ms per plan at batch 1 and plans/s at batch 64, for several step counts (same run)."""
    cfg = load_config(ROOT / "configs/compile-mo1g.yaml")
    planner = build_planner(cfg.planner)
    world = CompileWorld(cfg.world)
    eps = world.generate(64, 7, "canonical")
    reqs = [world.make_task(e).plan_request() for e in eps]
    fmm = build_planner({"type": "fmm"})
    rows = {}

    def timed(fn, repeats):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        return statistics.median(times)

    base = timed(lambda: fmm.plan(reqs[0]), 30)
    rows["fmm batch 1"] = {"ms_per_plan": 1000 * base, "ratio_to_fmm": 1.0}
    for steps in (5, 10, 20, 100):
        planner.config.num_inference_steps = steps
        one = timed(lambda: planner.plan(reqs[0]), 7 if steps < 100 else 3)
        many = timed(lambda: planner.plan_batch(reqs), 3 if steps < 100 else 1)
        rows[f"pip {steps} steps"] = {"ms_per_plan_batch1": 1000 * one, "plans_per_s_batch64": 64 / many,
                                      "ratio_to_fmm_batch1": one / base}
        print(steps, rows[f"pip {steps} steps"])
    save("speed", {"rows": rows, "baseline": "fmm.plan on the same request, median of 30"})


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    for name in ("table2", "table5", "replan-cost", "speed"):
        s = sub.add_parser(name)
        s.add_argument("--n", type=int, default=1000)
        s.add_argument("--setting", choices=["mo1g", "p-mo2g"], default="mo1g")
        s.add_argument("--rows", nargs="*", default=None)
        s.add_argument("overrides", nargs="*", default=[])
    args = p.parse_args()
    torch.set_num_threads(max(1, torch.get_num_threads()))
    {"table2": table2, "table5": table5, "replan-cost": replan_cost, "speed": speed}[args.what](args)


if __name__ == "__main__":
    main()
