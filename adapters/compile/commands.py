"""What the CompILE world adds to the command line: ``film-pip episodes compile``, one plan drawn
(``film-pip plan``), result trajectories drawn (``film-pip viz``) and ``film-pip demo``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import click

from adapters.compile.episodes import Episode, episode_line, read_episodes
from adapters.compile.generator import generate_episodes
from adapters.compile.task import CompileTask
from film_pip.grid import ACTION_NAMES
from film_pip.viz import draw_plan, episode_gif


def plan_once(task: CompileTask, planner, picture: str | Path) -> dict:
    episode = task.episode
    result = planner.plan(task.plan_request())
    draw_plan(task.labels(), task.label_names, picture, path_map=result.path_map, goal_map=result.goal_map,
              trajectory=result.waypoints, observed=task.observed, target=task.target_cell, route="plan",
              title=f"{episode.id}: {episode.instruction}\nfirst plan: {len(result.actions)} moves")
    return {"id": episode.id, "actions": [ACTION_NAMES[a] for a in result.actions],
            "waypoints": [list(c) for c in result.waypoints], "denoiser_calls": result.denoiser_calls,
            "seconds": round(result.seconds, 4), "repairs": result.repairs, "picture": str(picture)}


def draw_results(results: str | Path, episodes: str | Path, out_dir: str | Path, limit: int, gif: bool,
                 log: Callable[[str], None]) -> list[Path]:
    """One PNG (and with ``gif`` one GIF) per result line whose episode is in ``episodes``."""
    eps = {e.id: e for e in read_episodes(episodes) if not isinstance(e, Exception)}
    drawn: list[Path] = []
    for lineno, line in enumerate(Path(results).read_text().splitlines(), 1):
        if len(drawn) >= limit * (2 if gif else 1):
            break
        if not line.strip():
            continue
        try:
            res = json.loads(line)
        except json.JSONDecodeError as err:
            log(f"{results}: line {lineno}: not valid JSON ({err.msg}), skipped")
            continue
        if res.get("id") not in eps:
            log(f"{results}: line {lineno}: result {res.get('id')!r} is not in {episodes}, skipped")
            continue
        task = CompileTask(eps[res["id"]])
        status = "success" if res.get("success") else "failure"
        drawn.append(draw_plan(task.true_labels(), task.label_names, Path(out_dir) / f"{res['id']}.png",
                               trajectory=res["trajectory"], target=task.target_cell,
                               title=f"{res['id']}: {task.episode.instruction}\n{status} in {res['steps']} steps"))
        if gif:
            drawn.append(episode_gif(task.true_labels(), task.label_names, res["trajectory"],
                                     Path(out_dir) / f"{res['id']}.gif", target=task.target_cell, title=res["id"]))
    return drawn


def demo(world, planner, otf, out_dir: str | Path, n: int, seed: int, echo: Callable[[str], None]) -> dict:
    """Plan and execute ``n`` fresh episodes, a picture of each, and their summary."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    eps: list[Episode] = world.generate(n, seed)
    (out / "episodes.jsonl").write_text("".join(episode_line(e) + "\n" for e in eps))
    for suffix in (".jsonl", ".metrics.jsonl", ".summary.json"):
        (out / f"results{suffix}").unlink(missing_ok=True)
    summary = world.evaluate(planner, eps, otf, batch_size=n, output=out / "results.jsonl", viz_dir=out,
                             progress=False)
    for line in (out / "results.jsonl").read_text().splitlines():
        r = json.loads(line)
        echo(f"{r['id']}: {'success' if r['success'] else 'FAIL'} in {r['steps']} steps, "
             f"{r['replans']} plans, {r['denoiser_calls']} denoiser calls -> {out / (r['id'] + '.png')}")
    return summary


@click.command("compile")
@click.option("--setting", type=click.Choice(["mo1g", "p-mo2g"]), default="mo1g", show_default=True,
              help="MO1G: go to one object; P-MO2G: to one object by way of another")
@click.option("--n", "n", type=int, default=1000, show_default=True, help="episodes to write")
@click.option("--seed", type=int, default=0, show_default=True, help="seed of the grids and sentences")
@click.option("--phrasings", type=click.Choice(["canonical", "train", "heldout"]), default="canonical",
              show_default=True, help="canonical: the paper's sentence; train / heldout: paraphrase sets")
@click.option("--authors-generator", is_flag=True,
              help="the authors' easier setting: route on an empty grid, obstacles placed off it")
@click.option("--size", type=int, default=16, show_default=True, help="grid side")
def episodes_command(setting: str, n: int, seed: int, phrasings: str, authors_generator: bool, size: int) -> None:
    """CompILE grid-world episodes (MO1G or P-MO2G)."""
    for ep in generate_episodes(setting, n, seed, size=(size, size), phrasings=phrasings,
                                obstacles_first=not authors_generator):
        click.echo(episode_line(ep))
