"""Kuka block stacking and rearrangement in pybullet: the Table 3 analog.

    python benchmarks/kuka_bench.py table3 --n 100               # every row, every column
    python benchmarks/kuka_bench.py table3 --n 100 --rows expert  # one row
    python benchmarks/kuka_bench.py table3 --n 100 --seed 600 --rows 'PIP w/ SI'  # a second seed
    python benchmarks/kuka_bench.py table3 --n 100 --seed 700 --rows 'PIP, dev paraphrases (choice set)'

    python benchmarks/kuka_bench.py gif --config configs/kuka-stack-onehot.yaml  # docs/kuka-multi-stack.gif
    python benchmarks/kuka_bench.py recompute            # every cell again, from its per-episode files
    python benchmarks/kuka_bench.py timing --n 40        # planning time per step: the language planner / templates

Columns: single stack, single rearrange, multi stack, multi rearrange. Episodes
are written once per column and seed (``benchmarks/episodes/kuka-*.jsonl``, shipped); the CI rows use
the held-out paraphrases of the same episodes. Each cell's results are appended per episode (a killed
run resumes) to ``benchmarks/results/runs/kuka-*.jsonl`` (shipped), and the figures go to
``benchmarks/results/table3-kuka.json``; another seed than the default goes to its own
``table3-kuka-seed<S>.json``, which RESULTS shows as a second table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from adapters.kuka.episodes import generate_episode
from adapters.kuka.world import KukaWorld
from compile_bench import RESULTS, invocation, machine, ordered
from film_pip.config import load_config
from film_pip.planners import build_planner

ROOT = Path(__file__).resolve().parent.parent

EPISODES = ROOT / "benchmarks" / "episodes"
DEFAULT_SEED = 500
COLUMNS = [("single", "stack"), ("single", "rearrange"), ("multi", "stack"), ("multi", "rearrange")]
ROWS = {  # row -> (config per task, overrides, instructions of the episodes)
    "BC w/ one-hot": ("configs/kuka-bc.yaml", [], "simple"),
    # d3rlpy's DiscreteCQL over pick-and-place moves, on the same one-hot constraints (issue 33)
    "CQL w/ one-hot": ("configs/kuka-cql.yaml", [], "simple"),
    # a decision diffuser over the cubes' next states, its move read by inverse dynamics (issue 33)
    "DD w/ one-hot": ("configs/kuka-dd.yaml", [], "simple"),
    "PIP w/ one-hot": ("configs/kuka-{task}-onehot.yaml", [], "simple"),
    # the SI planner: kuka-si fine-tuned three times on the templates (builtin:kuka-si-ft3)
    "PIP w/ SI": ("configs/kuka-si-ft3.yaml", [], "simple"),
    # the paper's protocol: a planner trained on the two templates only (builtin:kuka-si), no reader
    "PIP w/ CI, paper protocol": ("configs/kuka-{task}-templates.yaml", [], "complex"),
    # the language planner (builtin:kuka-language, one command from scratch: configs/kuka-stack.yaml)
    "PIP w/ CI, grammar + MiniLM": ("configs/kuka-{task}.yaml", [], "complex"),
    # the same language planner on the two templates
    "PIP w/ SI, grammar + MiniLM": ("configs/kuka-{task}.yaml", [], "simple"),
    "expert": ("configs/kuka-{task}.yaml", ["planner.type=expert"], "simple"),
    # the paraphrases checkpoints and settings are chosen on (seed 700), never a reported figure
    "PIP, dev paraphrases (choice set)": ("configs/kuka-{task}.yaml", [], "dev"),
}
# Table 3 of the paper as printed: single stack, single rearrange, multi stack, multi rearrange (None: not
# reported). The paper quotes Diffuser's and Decision Diffuser's figures from their own papers (its [26], [27]).
PAPER = {
    "BC (paper)": (4.0, 20.0, 0.0, 0.0),
    "CQL (paper)": (0.0, 5.0, 0.0, 0.0),
    "Diffuser (paper, quoting Janner et al. 2022)": (45.6, 58.9, None, None),
    "Decision Diffuser (paper, quoting Ajay et al. 2023)": (58.0, 62.7, 60.3, 67.2),
    "PIP w/ one-hot (paper)": (97.05, 97.44, 96.94, 97.15),
    "PIP w/ SI (paper)": (99.5, 99.8, 98.38, 98.85),
    "PIP w/ CI (paper)": (98.7, 97.8, 97.33, 78.55),
}


def episode_file(task: str, mode: str, instructions: str, n: int, seed: int) -> Path:
    path = EPISODES / f"kuka-{task}-{mode}-{instructions}-n{n}-seed{seed}.jsonl"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(generate_episode(task, mode, i, seed, instructions).line() + "\n" for i in range(n)))
    return path


def table3(args) -> None:
    seed_tag = "" if args.seed == DEFAULT_SEED else f"-seed{args.seed}"
    name = RESULTS / f"table3-kuka{seed_tag}.json"
    data = json.loads(name.read_text()) if name.is_file() else {}
    cells = data.get("cells", {})
    for row, (config_t, overrides, instructions) in ROWS.items():
        if args.rows and row not in args.rows:
            continue
        for mode, task in COLUMNS:
            config = config_t.format(task=task)
            if args.si_checkpoint and row in ("PIP w/ CI, grammar + MiniLM", "PIP w/ SI, grammar + MiniLM",
                                              "PIP, dev paraphrases (choice set)"):
                overrides = [o for o in overrides if not o.startswith("planner.checkpoint=")] + [
                    f"planner.checkpoint={args.si_checkpoint}"]
            cfg = load_config(ROOT / config, overrides + [f"world.mode={mode}"])
            try:
                planner = build_planner(cfg.planner)
            except FileNotFoundError as err:
                print(f"skipping {row}: {err}")
                break
            eps = episode_file(task, mode, instructions, args.n, args.seed)
            tag = f"kuka-{mode}-{task}-n{args.n}{seed_tag}-" + row.lower().replace(" w/ ", "-").replace(" ", "")
            out = RESULTS / "runs" / f"{tag}.jsonl"
            if args.fresh:
                for suffix in (".jsonl", ".metrics.jsonl", ".summary.json"):
                    out.with_name(tag + suffix).unlink(missing_ok=True)
            started = time.perf_counter()
            summary = KukaWorld(cfg.world).evaluate(planner, KukaWorld(cfg.world).read(eps), output=out)
            summary["wall_seconds"] = round(time.perf_counter() - started, 1)
            summary["command"] = (f"film-pip eval {config} {' '.join(overrides + [f'world.mode={mode}'])} "
                                  f"--episodes {eps.relative_to(ROOT)} --output {tag}.jsonl")
            print(row, mode, task, json.dumps({k: round(v, 2) for k, v in summary.items() if isinstance(v, float)}))
            cells.setdefault(row, {})[f"{mode} {task}"] = summary
            data = json.loads(name.read_text()) if name.is_file() else {}  # other runs may have written
            data.setdefault("cells", {}).setdefault(row, {})[f"{mode} {task}"] = summary
            data["cells"] = ordered(data["cells"], ROWS)
            commands = data.get("commands", [])
            command = invocation()
            data.update({"machine": machine(), "date": time.strftime("%Y-%m-%d"), "episodes_per_cell": args.n,
                         "seed": args.seed, "commands": commands + [command] * (command not in commands),
                         "paper": PAPER})
            RESULTS.mkdir(parents=True, exist_ok=True)
            name.write_text(json.dumps(data, indent=2))


def recompute(args) -> None:
    """Each cell of the Table 3 files again from its shipped per-episode results (benchmarks/recompute.py)."""
    from recompute import main as recompute_tables

    recompute_tables(["table3-kuka"])


def timing(args) -> None:
    """Planning time per pick-and-place: each config's planner on the same scenes, interleaved, in one run.

    Every request is planned once untimed first (the instruction's text encoding is then cached, as it is
    for every later step of an episode), then timed ``--repeats`` times per planner in turn."""
    import statistics

    import torch

    eps = list(KukaWorld().read(episode_file("stack", "multi", "simple", args.n, args.seed)))
    configs = [args.baseline, args.config]
    planners = [build_planner(load_config(ROOT / c, ["world.mode=multi"]).planner) for c in configs]
    world = KukaWorld(load_config(ROOT / args.config, ["world.mode=multi"]).world)
    from adapters.kuka.task import KukaTask

    requests = [world.request(KukaTask(ep, world.scene)) for ep in eps]
    times: list[list[float]] = [[], []]
    for req in requests:
        for p in planners:
            p.plan_batch([req])
        for _ in range(args.repeats):
            for k, p in enumerate(planners):
                started = time.perf_counter()
                p.plan_batch([req])
                times[k].append(1000 * (time.perf_counter() - started))
    rows = {}
    for c, t in zip(configs, times):
        rows[c] = {"median_ms_per_step": statistics.median(t), "mean_ms_per_step": statistics.fmean(t), "plans": len(t)}
    base = rows[args.baseline]
    for r in rows.values():
        r["ratio_median"] = r["median_ms_per_step"] / base["median_ms_per_step"]
        r["ratio_mean"] = r["mean_ms_per_step"] / base["mean_ms_per_step"]
    out = {"command": invocation(), "machine": machine(), "date": time.strftime("%Y-%m-%d"),
           "threads": torch.get_num_threads(), "baseline": args.baseline, "episodes": args.n, "rows": rows}
    (RESULTS / "kuka-timing.json").write_text(json.dumps(out, indent=2))
    print(json.dumps(rows, indent=1))


def gif(args) -> None:
    """Film one multi-stack episode of the benchmark file with a shipped planner."""
    from adapters.kuka.render import episode_gif

    cfg = load_config(ROOT / args.config, ["world.mode=multi"])
    world = KukaWorld(cfg.world)
    episode = list(world.read(episode_file("stack", "multi", "simple", 100, args.seed)))[args.index]
    out, result = episode_gif(world, build_planner(cfg.planner), episode, ROOT / "docs" / "kuka-multi-stack.gif")
    print(out, json.dumps({k: result[k] for k in ("id", "satisfied", "total")}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("table3")
    s.add_argument("--n", type=int, default=100, help="episodes per cell")
    s.add_argument("--seed", type=int, default=DEFAULT_SEED)
    s.add_argument("--rows", nargs="*", default=None)
    s.add_argument("--fresh", action="store_true", help="discard a cell's earlier results instead of resuming")
    s.add_argument("--si-checkpoint", default=None,
                   help="a run's checkpoint for the language planner's rows instead of the configs' (builtin:kuka-language)")
    sub.add_parser("recompute")
    s = sub.add_parser("timing")
    s.add_argument("--n", type=int, default=40, help="multi-stack scenes, each planned --repeats times per planner")
    s.add_argument("--seed", type=int, default=DEFAULT_SEED)
    s.add_argument("--repeats", type=int, default=3)
    s.add_argument("--baseline", default="configs/kuka-stack-templates.yaml")
    s.add_argument("--config", default="configs/kuka-stack.yaml")
    s = sub.add_parser("gif")
    s.add_argument("--seed", type=int, default=DEFAULT_SEED)
    s.add_argument("--index", type=int, default=0, help="which episode of the multi-stack file")
    s.add_argument("--config", default="configs/kuka-stack.yaml")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    {"table3": table3, "gif": gif, "recompute": recompute, "timing": timing}[args.cmd](args)


if __name__ == "__main__":
    main()
