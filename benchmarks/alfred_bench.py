"""ALFRED navigation at map level: the Table 1 analog (valid_seen / valid_unseen, full / partial).

    python benchmarks/alfred_bench.py table1 --trajectories 60            # a seeded sample of each split
    python benchmarks/alfred_bench.py table1 --trajectories 0 --rows FMM  # every trajectory
    python benchmarks/alfred_bench.py timing --episodes 60                # planning ms / step, PIP vs FMM

Episodes are whole trajectories (all their navigation subgoals and annotations), so task SR and GC are
meaningful on a sample. Figures go to ``benchmarks/results/table1-alfred-t<N>.json``; planning ms per step of
every backend is measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import time
from pathlib import Path

from adapters.alfred.data import AlfredDataError, floor_plan_of, iter_trajectories, trajectory_files
from adapters.alfred.episodes import EpisodeError, build_episodes, episode_line
from adapters.alfred.world import AlfredNavWorld
from compile_bench import RESULTS, invocation, machine
from film_pip.config import load_config
from film_pip.planners import build_planner

ROOT = Path(__file__).resolve().parent.parent

EPISODES = ROOT / "benchmarks" / "episodes"
ROWS = {
    # FILM's own planner, action for action (adapters/film/film_exact.py)
    "FILM (FMM, exact)": ("configs/alfred-nav-film.yaml", []),
    # the improved FILM-style planner (adapters/film/fmm_backend.py); RESULTS shows it as
    # "FILM-style FMM (improved)", and its results files keep this key's name
    "FMM (FILM's exploration)": ("configs/alfred-nav-fmm.yaml", []),
    "FMM + frontier": ("configs/alfred-nav-fmm.yaml", ["planner.exploration=frontier"]),
    "PIP": ("configs/alfred-nav-pip.yaml", []),
    "PIP - g": ("configs/alfred-nav-pip.yaml", ["planner.checkpoint=runs/alfred-nav-no-g/final"]),
    "PIP, instruction frame": ("configs/alfred-nav-pip-instruction.yaml", []),
    "PIP, without the hedge": ("configs/alfred-nav-pip.yaml", ["world.arrival.hedge_reach_m=null"]),
    # belief search against the frontier fallback (adapters/film/search.py, adapters/film/room_prior.py)
    "PIP, frontier search": ("configs/alfred-nav-pip.yaml", ["world.search.strategy=frontier"]),
    "PIP, room prior": ("configs/alfred-nav-pip.yaml", ["world.search.room_prior=builtin:alfred-train"]),
    # rejected (benchmarks/NOTES.md): the instance the step's words point at (adapters/film/instance_grounding.py)
    "PIP, instance grounding (rejected)": ("configs/alfred-nav-pip.yaml", ["world.arrival.ground_instances=true"]),
    # rejected on the holdout: a checkpoint that also reads the next step's description, trained by
    # film-pip train configs/alfred-nav-pip.yaml world.next_step_instruction=true text_encoder.max_length=80
    # train.output_dir=runs/alfred-nav-next
    "PIP, next step (rejected)": ("configs/alfred-nav-pip.yaml", [
        "world.next_step_instruction=true", "text_encoder.max_length=80", "planner.checkpoint=runs/alfred-nav-next/final"]),
    # rejected on the holdout and valid_seen (benchmarks/NOTES.md): the shipped checkpoint fine-tuned 300 steps
    # on states that oversample targets with several instances:
    # film-pip train configs/alfred-nav-pip.yaml world.train_multi_instance_states=6
    # train.init_from=builtin:alfred-nav train.max_steps=300 train.learning_rate=0.0003 train.warmup_steps=20
    # train.eval_every=0 data.seed=2 data.episodes=4000 train.output_dir=runs/alfred-nav-multi
    "PIP, multi-instance states (rejected)": ("configs/alfred-nav-pip.yaml", ["planner.checkpoint=runs/alfred-nav-multi/final"]),
    # the instance ranker learnt on the train split picks which of several instances the last leg goes for
    # (adapters/film/instance_ranker.py; trained by python -m adapters.alfred.ranker_training)
    "PIP + instance ranker": ("configs/alfred-nav-pip.yaml", ["world.arrival.instance_ranker=builtin:alfred-train"]),
    # the same ranker with 11 relation features (side of a named type, touching it, far/near, behind):
    # python -m adapters.alfred.ranker_training --out adapters/film/rankers/alfred-relations
    "PIP + instance ranker, relations": ("configs/alfred-nav-pip.yaml",
                                         ["world.arrival.instance_ranker=builtin:alfred-relations"]),
    "expert": ("configs/alfred-nav-fmm.yaml", ["planner.type=expert"]),
}


def episode_file(split: str, trajectories: int, seed: int) -> Path:
    """The seeded sample of ``split``'s trajectories as an episode file (written once). ``holdout``: the
    train split's trajectories on the floor plans that configs/alfred-nav-pip.yaml keeps out of training
    (and the room prior keeps out of its table), for choosing settings without the valid splits."""
    path = EPISODES / f"alfred-{split}-t{trajectories or 'all'}-seed{seed}.jsonl"
    if not path.is_file():
        source = "train" if split == "holdout" else split
        files = trajectory_files(source)
        if split == "holdout":
            held = set(load_config(ROOT / "configs" / "alfred-nav-pip.yaml").world.holdout_floor_plans)
            files = [f for f in files if floor_plan_of(f) in held]
        if trajectories:
            files = sorted(random.Random(seed).sample(files, min(trajectories, len(files))))
        lines = [episode_line(e) for t in iter_trajectories(source, files=files) if not isinstance(t, AlfredDataError)
                 for e in build_episodes(t) if not isinstance(e, EpisodeError)]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(line + "\n" for line in lines))
    return path


def run_row(config: str, overrides: list[str], episodes: Path, tag: str, fresh: bool = False,
            workers: int = 1) -> dict | None:
    """One row on one episode file. Results are appended as episodes finish, so a killed run resumes
    where it stopped; ``fresh`` starts over (after a planner change); ``workers``: ``film-pip eval
    --workers N``, the same result file."""
    cfg = load_config(ROOT / config, overrides)
    try:
        planner = build_planner(cfg.planner)
    except FileNotFoundError as err:
        print(f"skipping {tag}: {err}")
        return None
    world = AlfredNavWorld(cfg.world)
    out = RESULTS / "runs" / f"{tag}.jsonl"
    if fresh:
        for suffix in (".jsonl", ".metrics.jsonl", ".summary.json"):
            out.with_name(tag + suffix).unlink(missing_ok=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if workers > 1:
        from film_pip.sharded_eval import evaluate_sharded

        summary = evaluate_sharded(str(ROOT / config), overrides, str(episodes), out, workers, planner=planner)
        summary["workers"] = workers
    else:
        summary = world.evaluate(planner, world.read(episodes), output=out, progress=True)
    summary["wall_seconds"] = round(time.perf_counter() - started, 1)
    summary["machine"] = machine()  # rows of one table may come from different runs and machines
    summary["command"] = (f"film-pip eval {config} {' '.join(overrides)} --episodes {episodes.relative_to(ROOT)} "
                          f"--output {tag}.jsonl").replace("  ", " ")
    print(tag, json.dumps({k: round(summary[k], 2) for k in ("sr", "plw_sr", "task_sr", "gc", "collisions")}))
    return summary


def table1(args) -> None:
    for split in args.splits:
        eps = episode_file(split, args.trajectories, args.seed)
        for obs in args.observability:
            for row, (config, overrides) in ROWS.items():
                if args.rows and row not in args.rows:
                    continue
                name = re.sub(r"[^a-z0-9]", "", row.split(" (")[0].replace("-", "minus").replace("+", "plus").lower())
                tag = f"alfred-{split}-t{args.trajectories or 'all'}-{obs}-{name}"
                result = run_row(config, overrides + [f"world.observability={obs}"] + args.overrides, eps, tag, args.fresh,
                                 args.workers)
                if result is not None:
                    save_row(args, f"{split}, {obs}", row, result)


def save_row(args, setting: str, row: str, result: dict) -> None:
    """Merge one row into table1-alfred-t<N>.json at once (re-read first: other runs may write it too)."""
    name = RESULTS / f"table1-alfred-t{args.trajectories or 'all'}.json"  # one file per sample size
    RESULTS.mkdir(parents=True, exist_ok=True)
    data = json.loads(name.read_text()) if name.is_file() else {}
    settings = data.get("settings", {})
    settings.setdefault(setting, {})[row] = result
    commands = data.get("commands", [])
    command = invocation()
    name.write_text(json.dumps({
        "machine": data.get("machine", machine()), "commands": commands + [command] * (command not in commands),
        "date": time.strftime("%Y-%m-%d"), "trajectories_per_split": args.trajectories or "all",
        "seed": args.seed, "settings": settings}, indent=2))


def timing(args) -> None:
    """Planning ms per step of each row on the same episodes, interleaved episode by episode in one
    process and one thread, so that the ratio to the first row (FMM) is fair; medians over episodes."""
    import statistics

    import torch
    from tqdm.auto import tqdm

    torch.set_num_threads(args.threads)
    eps_path = episode_file(args.split, args.trajectories, args.seed)
    players = {}
    for row in args.rows:
        config, overrides = ROWS[row]
        cfg = load_config(ROOT / config, overrides + [f"world.observability={args.observability}"] + args.overrides)
        players[row] = (AlfredNavWorld(cfg.world), build_planner(cfg.planner))
    world = next(iter(players.values()))[0]
    episodes = [e for e in world.read(eps_path) if not isinstance(e, EpisodeError)]
    episodes = random.Random(args.seed).sample(episodes, min(args.episodes, len(episodes)))
    per_step: dict[str, list[float]] = {row: [] for row in players}
    success: dict[str, list[bool]] = {row: [] for row in players}
    for ep in tqdm(episodes, desc="episodes", dynamic_ncols=True):
        for row, (w, planner) in players.items():
            task, stats = w.play(planner, ep)
            per_step[row].append(1000.0 * stats["planning_seconds"] / max(task.steps, 1))
            success[row].append(task.success)
    base = statistics.median(per_step[args.rows[0]])
    rows = {row: {"median_ms_per_step": round(statistics.median(v), 3), "mean_ms_per_step": round(statistics.fmean(v), 3),
                  "ratio_to_" + args.rows[0].split(" (")[0].lower(): round(statistics.median(v) / base, 3),
                  "sr": round(100.0 * sum(success[row]) / len(success[row]), 1)}
            for row, v in per_step.items()}
    for row, r in rows.items():
        print(row, json.dumps(r))
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "alfred-timing.json").write_text(json.dumps({
        "machine": machine(), "command": invocation(),
        "date": time.strftime("%Y-%m-%d"), "split": args.split, "observability": args.observability,
        "episodes": len(episodes), "threads": args.threads, "overrides": args.overrides, "rows": rows}, indent=2))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("table1")
    s.add_argument("--trajectories", type=int, default=60, help="trajectories sampled per split (0 = all)")
    s.add_argument("--seed", type=int, default=300)
    s.add_argument("--splits", nargs="*", default=["valid_seen", "valid_unseen"],
                   help="valid_seen, valid_unseen, or holdout (train-split floor plans kept out of training)")
    s.add_argument("--observability", nargs="*", default=["partial", "full"])
    s.add_argument("--rows", nargs="*", default=None)
    s.add_argument("--fresh", action="store_true", help="discard a row's earlier results instead of resuming")
    s.add_argument("--workers", type=int, default=1, help="episodes in N processes (film-pip eval --workers N)")
    s.add_argument("overrides", nargs="*", default=[])
    s = sub.add_parser("timing")
    s.add_argument("--split", default="valid_unseen")
    s.add_argument("--observability", default="partial")
    s.add_argument("--trajectories", type=int, default=20, help="the table1 sample the episodes come from")
    s.add_argument("--episodes", type=int, default=60)
    s.add_argument("--seed", type=int, default=300)
    s.add_argument("--threads", type=int, default=1, help="torch threads (FMM is single-threaded)")
    s.add_argument("--rows", nargs="*", default=["FMM (FILM's exploration)", "PIP"])
    s.add_argument("overrides", nargs="*", default=[])
    args = p.parse_args()
    {"table1": table1, "timing": timing}[args.cmd](args)


if __name__ == "__main__":
    main()
