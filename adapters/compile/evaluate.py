"""Run a planner over CompILE episodes and score them (docs/worlds.md's metrics).

Result lines follow the public format exactly and are appended and flushed per episode. The
paper's plan metrics need the painted plan, which a result line does not carry, so they go to a
sidecar ``OUT.metrics.jsonl`` (same ids). A rerun skips ids already in OUT, so a killed run
resumes where it stopped; the summary is computed over everything in the files.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from adapters.compile.episodes import Episode, EpisodeError
from adapters.compile.task import CompileTask
from film_pip.config import OnTheFlyConfig
from film_pip.episode_files import metrics_path, repair_results, write_record
from film_pip.onthefly import RunStats, run_lockstep
from film_pip.planners.base import Planner
from film_pip.viz import draw_plan


def plan_metrics(task: CompileTask, stats: RunStats) -> dict:
    """The paper's Table 2 metrics for one episode.

    P, the predicted path, is the executed trajectory plus the last plan's painted path cells.
    Coverage SR: P holds both the true start and the target. Precision and recall compare P with
    the expert path's cells. GD is the Euclidean distance from the final cell to the target.
    """
    cells = set(task.trajectory)
    if stats.last_plan is not None:
        cells |= {(int(r), int(c)) for r, c in zip(*np.nonzero(stats.last_plan.path_map >= 0.5))}
    expert = set(task.expert_path() or [])
    hit = len(cells & expert)
    start = tuple(task.episode.agent)
    return {
        "id": task.episode.id,
        "coverage": bool(start in cells and task.target_cell in cells),
        "gd": math.dist(task.agent, task.target_cell),
        "precision": hit / len(cells) if cells else 0.0,
        "recall": hit / len(expert) if expert else 0.0,
        "repairs": stats.repairs,
        "fallbacks": stats.fallbacks,
    }


def draw_episode(task: CompileTask, stats: RunStats, path: Path) -> Path:
    plan = stats.first_plan
    status = "success" if task.success else "failure"
    start = CompileTask(task.episode)  # the map as it was at the start, with the target visible
    return draw_plan(
        start.true_labels(), task.label_names, path, target=task.target_cell,
        path_map=plan.path_map if plan else None, goal_map=plan.goal_map if plan else None,
        trajectory=task.trajectory, observed=task.observed,
        title=f"{task.episode.id}: {task.episode.instruction}\n{status} in {task.steps} steps, "
              f"{stats.replans} plans, {stats.denoiser_calls} denoiser calls",
    )


def result_line(task: CompileTask, stats: RunStats) -> dict:
    return {
        "id": task.episode.id,
        "success": task.success,
        "trajectory": [list(c) for c in task.trajectory],
        "steps": task.steps,
        "collisions": task.collisions,
        "refused_moves": stats.refused_moves,
        "replans": stats.replans,
        "denoiser_calls": stats.denoiser_calls,
        "planning_seconds": round(stats.planning_seconds, 6),
    }


def summarize(results: list[dict], metrics: list[dict]) -> dict:
    n = len(results)
    if n == 0:
        return {"episodes": 0}
    mean = lambda rows, k: float(np.mean([r[k] for r in rows])) if rows else float("nan")  # noqa: E731
    prec, rec = mean(metrics, "precision"), mean(metrics, "recall")
    return {
        "episodes": n,
        "executed_sr": 100.0 * mean(results, "success"),
        "coverage_sr": 100.0 * mean(metrics, "coverage"),
        "gd": mean(metrics, "gd"),
        "path_precision": 100.0 * prec,
        "path_recall": 100.0 * rec,
        "path_f1": 100.0 * (2 * prec * rec / (prec + rec) if prec + rec > 0 else 0.0),
        "collisions": int(sum(r["collisions"] for r in results)),
        # moves the runner refused (into cells known to be blocked): not collisions, but not the planner's merit
        "refused_moves": int(sum(r.get("refused_moves", 0) for r in results)),
        "psi_repairs": int(sum(m["repairs"] for m in metrics)),
        "psi_fallbacks": int(sum(m["fallbacks"] for m in metrics)),
        "steps_mean": mean(results, "steps"),
        "replans_mean": mean(results, "replans"),
        "denoiser_calls_mean": mean(results, "denoiser_calls"),
        "planning_seconds_mean": mean(results, "planning_seconds"),
    }


def _read_jsonl(path: Path) -> list[dict]:
    rows = []
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
    return rows


def run_batches(planner: Planner, episodes: list[Episode], otf: OnTheFlyConfig, batch_size: int,
                progress: bool = False, make_task: Callable[[Episode], CompileTask] = CompileTask,
                ) -> Iterable[tuple[CompileTask, RunStats]]:
    bar = tqdm(total=len(episodes), desc="episodes", disable=not progress, dynamic_ncols=True)
    by_size: dict[tuple, list[Episode]] = {}
    for ep in episodes:  # a lockstep batch plans one canvas size; an odd-sized episode waits for its own
        by_size.setdefault(tuple(ep.size), []).append(ep)
    for group in by_size.values():
        for start in range(0, len(group), batch_size):
            tasks = [make_task(ep) for ep in group[start: start + batch_size]]
            planner.reset()
            for task, stats in zip(tasks, run_lockstep(tasks, planner, otf)):
                bar.update(1)
                yield task, stats
    bar.close()


def evaluate(planner: Planner, items: Iterable[Episode | EpisodeError], otf: OnTheFlyConfig,
             batch_size: int = 64, output: str | Path | None = None, progress: bool = True,
             viz_dir: str | Path | None = None, log=lambda m: print(m, file=sys.stderr),
             make_task: Callable[[Episode], CompileTask] = CompileTask) -> dict:
    out = Path(output) if output else None
    sidecar = metrics_path(out) if out else None
    done_ids = repair_results(out, log) if out else set()
    episodes, invalid, seen = [], 0, set()
    for item in items:
        if isinstance(item, EpisodeError):
            invalid += 1
            log(f"skipped {item}")
        elif item.id in seen:
            invalid += 1
            log(f"skipped episode {item.id!r}: duplicate id")
        else:
            seen.add(item.id)
            if item.id not in done_ids:
                episodes.append(item)
    if done_ids and out:
        log(f"resuming: {len(done_ids)} episodes already in {out}, {len(episodes)} to run")
    results, metrics = [], []
    fres = open(out, "a") if out else None
    fmet = open(sidecar, "a") if sidecar else None
    try:
        for task, stats in run_batches(planner, episodes, otf, batch_size, progress, make_task):
            res, met = result_line(task, stats), plan_metrics(task, stats)
            results.append(res)
            metrics.append(met)
            if fres and fmet:
                write_record(fres, res)
                write_record(fmet, met)
            if viz_dir is not None:
                draw_episode(task, stats, Path(viz_dir) / f"{task.episode.id}.png")
    finally:
        for f in (fres, fmet):
            if f:
                f.close()
    if out:
        keep = seen or None
        results = [r for r in _read_jsonl(out) if keep is None or r["id"] in keep]
        metrics = [m for m in _read_jsonl(sidecar) if keep is None or m["id"] in keep]  # type: ignore[arg-type]
    summary = {**summarize(results, metrics), "invalid_lines": invalid}
    if out:
        out.with_name(out.name.removesuffix(".jsonl") + ".summary.json").write_text(json.dumps(summary, indent=2))
    return summary
