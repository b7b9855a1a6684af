"""The ``film-pip`` command line. Each subcommand takes a YAML config plus dotted overrides."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import click

from film_pip import registry
from film_pip.config import ConfigError, ExperimentConfig, load_config

CONFIGS = Path(__file__).resolve().parent.parent / "configs"


def _load(config: str, overrides: tuple[str, ...]) -> ExperimentConfig:
    try:
        return load_config(config, list(overrides))
    except ConfigError as err:
        raise click.ClickException(f"config error: {err}") from None


def _world(cfg: ExperimentConfig):
    return registry.worlds.get(cfg.world.type)(cfg.world)


def _planner(cfg: ExperimentConfig):
    from film_pip.planners import build_planner

    try:
        return build_planner(cfg.planner)
    except FileNotFoundError as err:
        raise click.ClickException(str(err)) from None


@click.group()
@click.option("-v", "--verbose", is_flag=True, help="debug logging")
def main(verbose: bool) -> None:
    """film-pip: planning as inpainting, as a planner slot for FILM-style agents."""
    logging.basicConfig(level=logging.DEBUG if verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--resume", is_flag=True, help="continue from the run folder's latest checkpoint")
def train(config: str, overrides: tuple[str, ...], resume: bool) -> None:
    """Train a PIP planner: film-pip train configs/compile-mo1g.yaml [key=value ...]"""
    from film_pip.training import train as run_training

    cfg = _load(config, overrides)
    final = run_training(cfg, resume=resume, log=lambda m: click.echo(m, err=True))
    click.echo(str(final))


@main.command("eval")
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--output", required=True, type=click.Path(dir_okay=False),
              help="result JSONL, appended per episode; OUT.summary.json is written beside it")
@click.option("--viz", "viz_dir", default=None, help="write a picture of each episode's plan here")
@click.option("--quiet", is_flag=True, help="no progress bar")
def evaluate(config: str, overrides: tuple[str, ...], episodes_file: str, output: str,
             viz_dir: str | None, quiet: bool) -> None:
    """Run a planner over an episode file and score it."""
    cfg = _load(config, overrides)
    world, planner = _world(cfg), _planner(cfg)
    summary = world.evaluate(planner, world.read(episodes_file), cfg.onthefly,
                             batch_size=cfg.eval.batch_size, output=output,
                             viz_dir=viz_dir or cfg.eval.viz_dir, progress=not quiet)
    click.echo(json.dumps(summary, indent=2))


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--output", default="runs/replay", show_default=True,
              help="folder for results.jsonl (appended per episode, resumable), the summary and the GIFs")
@click.option("--limit", type=int, default=None, help="only the first N recordings")
@click.option("--quiet", is_flag=True, help="no progress bar")
def run(config: str, overrides: tuple[str, ...], output: str, limit: int | None, quiet: bool) -> None:
    """Run recorded episodes through perception -> mapping -> planner (world.type: replica)."""
    cfg = _load(config, overrides)
    world, planner = _world(cfg), _planner(cfg)
    if not hasattr(world, "run"):
        raise click.ClickException(f"world type {cfg.world.type!r} has no recordings to run; use world.type=replica")
    summary = world.run(planner, output, progress=not quiet, limit=limit,
                        log=lambda m: click.echo(m, err=True), echo=click.echo)
    click.echo(json.dumps(summary, indent=2))


@main.command()
@click.option("--split", type=click.Choice(["train", "valid_seen", "valid_unseen"]), required=True)
@click.option("--n", "n", type=int, default=10)
@click.option("--out", "out", required=True, help="one episode folder each is written under this folder")
@click.option("--seed", type=int, default=0, help="which episodes are drawn")
@click.option("--max-actions", type=int, default=None, help="only experts of at most this many moves")
@click.option("--alfred-root", default=None, help="ALFRED data folder (default: ../shared/alfred beside the checkout)")
def record(split: str, n: int, out: str, seed: int, max_actions: int | None, alfred_root: str | None) -> None:
    """Replay ALFRED experts in pybullet replica scenes and record them (DESIGN.md 6.4)."""
    from adapters.alfred.data import AlfredDataError
    from adapters.replica.record import record as record_episodes

    try:
        paths = record_episodes(split, n, out, seed, alfred_root, max_actions, log=lambda m: click.echo(m, err=True))
    except AlfredDataError as err:
        raise click.ClickException(str(err)) from None
    for path in paths:
        click.echo(str(path))


@main.group()
def episodes() -> None:
    """Write benchmark episode files (JSON Lines on stdout)."""


@episodes.command("compile")
@click.option("--setting", type=click.Choice(["mo1g", "p-mo2g"]), default="mo1g")
@click.option("--n", "n", type=int, default=1000)
@click.option("--seed", type=int, default=0)
@click.option("--phrasings", type=click.Choice(["canonical", "train", "heldout"]), default="canonical")
@click.option("--authors-generator", is_flag=True,
              help="the authors' easier setting: route on an empty grid, obstacles placed off it")
@click.option("--size", type=int, default=16)
def episodes_compile(setting: str, n: int, seed: int, phrasings: str, authors_generator: bool, size: int) -> None:
    from adapters.compile.episodes import episode_line
    from adapters.compile.world import CompileWorld, CompileWorldConfig

    world = CompileWorld(CompileWorldConfig(setting=setting, obstacles_first=not authors_generator,
                                            size=(size, size)))
    for ep in world.generate(n, seed, phrasings):
        click.echo(episode_line(ep))


@episodes.command("alfred")
@click.option("--split", type=click.Choice(["train", "valid_seen", "valid_unseen"]), required=True)
@click.option("--alfred-root", default=None, help="ALFRED data folder (default: ../shared/alfred beside the checkout)")
@click.option("--limit", type=int, default=None, help="only the first N trajectories")
def episodes_alfred(split: str, alfred_root: str | None, limit: int | None) -> None:
    """One navigation episode per GotoLocation subgoal and annotation (DESIGN.md 6.3)."""
    from adapters.alfred.data import AlfredDataError, iter_trajectories
    from adapters.alfred.episodes import build_episodes, write_episodes

    def items():
        for traj in iter_trajectories(split, alfred_root, limit):
            if isinstance(traj, AlfredDataError):
                yield traj
            else:
                yield from build_episodes(traj)

    try:
        n = write_episodes(items(), sys.stdout, log=lambda m: click.echo(m, err=True))
    except AlfredDataError as err:
        raise click.ClickException(str(err)) from None
    click.echo(f"{n} episodes", err=True)


@episodes.command("kuka")
@click.option("--task", type=click.Choice(["stack", "rearrange"]), required=True)
@click.option("--mode", type=click.Choice(["single", "multi"]), required=True)
@click.option("--n", "n", type=int, default=100)
@click.option("--seed", type=int, default=0)
@click.option("--instructions", type=click.Choice(["simple", "complex", "dev", "grammar"]), default="simple",
              help="simple: the two trained templates; complex: the held-out paraphrases (CI); dev: the "
                   "paraphrases settings are chosen on; grammar: the training grammar")
@click.option("--templates", "templates_file", type=click.Path(exists=True, dir_okay=False), default=None,
              help="your own phrasings instead: one template a line with {top} and {bottom}, drawn at random")
def episodes_kuka(task: str, mode: str, n: int, seed: int, instructions: str, templates_file: str | None) -> None:
    """Kuka block stacking / rearrangement episodes."""
    import dataclasses
    import random

    from adapters.kuka.episodes import EpisodeError, generate_episode, read_templates

    try:
        templates = read_templates(templates_file) if templates_file else None
    except EpisodeError as err:
        raise click.ClickException(str(err)) from None
    rng = random.Random(f"templates-{seed}")
    for i in range(n):
        ep = generate_episode(task, mode, i, seed, instructions)
        if templates:
            said = [rng.choice(templates).format(top=t, bottom=b) for t, b in ep.constraints]
            ep = dataclasses.replace(ep, instructions=[s[0].upper() + s[1:] for s in said])
        click.echo(ep.line())


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--index", type=int, default=0, help="which valid episode of the file (0-based)")
@click.option("--out", "out", default="plan.png", help="picture of the canvas and the painted plan")
def plan(config: str, overrides: tuple[str, ...], episodes_file: str, index: int, out: str) -> None:
    """Plan once for one episode, print the moves and draw the painted plan."""
    from film_pip.grid import ACTION_NAMES
    from film_pip.viz import draw_plan

    cfg = _load(config, overrides)
    world, planner = _world(cfg), _planner(cfg)
    valid = [e for e in world.read(episodes_file) if not isinstance(e, Exception)]
    if not 0 <= index < len(valid):
        raise click.ClickException(f"--index {index}: the file has {len(valid)} valid episodes")
    task = world.make_task(valid[index])
    result = planner.plan(task.plan_request())
    draw_plan(task.labels(), task.label_names, out, path_map=result.path_map, goal_map=result.goal_map,
              trajectory=result.waypoints, observed=task.observed,
              title=f"{valid[index].id}: {valid[index].instruction}")
    click.echo(json.dumps({"id": valid[index].id, "actions": [ACTION_NAMES[a] for a in result.actions],
                           "waypoints": [list(c) for c in result.waypoints],
                           "denoiser_calls": result.denoiser_calls, "seconds": round(result.seconds, 4),
                           "repairs": result.repairs, "picture": out}))


@main.command()
@click.argument("results", type=click.Path(exists=True, dir_okay=False))
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--out", "out_dir", default="viz", help="folder for one PNG per episode")
@click.option("--limit", type=int, default=20)
@click.option("--gif", is_flag=True, help="also write an animated GIF of each episode")
def viz(results: str, episodes_file: str, out_dir: str, limit: int, gif: bool) -> None:
    """Draw result trajectories on their maps (no planner needed)."""
    from adapters.compile.episodes import read_episodes
    from adapters.compile.task import CompileTask
    from film_pip.viz import draw_plan

    eps = {e.id: e for e in read_episodes(episodes_file) if not isinstance(e, Exception)}
    written = 0
    for line in Path(results).read_text().splitlines():
        if written >= limit:
            break
        res = json.loads(line)
        if res.get("id") not in eps:
            click.echo(f"skipped result {res.get('id')!r}: not in {episodes_file}", err=True)
            continue
        task = CompileTask(eps[res["id"]])
        path = draw_plan(task.true_labels(), task.label_names, Path(out_dir) / f"{res['id']}.png",
                         trajectory=res["trajectory"], target=task.target_cell,
                         title=f"{res['id']}: {'success' if res['success'] else 'failure'}, {res['steps']} steps")
        written += 1
        click.echo(str(path))
        if gif:
            from film_pip.viz import episode_gif

            click.echo(str(episode_gif(task.true_labels(), task.label_names, res["trajectory"],
                                       Path(out_dir) / f"{res['id']}.gif", target=task.target_cell,
                                       title=res["id"])))


@main.command()
@click.option("--setting", type=click.Choice(["mo1g", "p-mo2g"]), default="mo1g")
@click.option("--n", "n", type=int, default=6)
@click.option("--seed", type=int, default=2026)
@click.option("--out", "out_dir", default="demo", help="folder for pictures and results")
def demo(setting: str, n: int, seed: int, out_dir: str) -> None:
    """The main job for now: plan and execute a few CompILE episodes with the shipped checkpoint."""
    from adapters.compile.episodes import episode_line

    cfg = _load(str(CONFIGS / f"compile-{setting}.yaml"), ())
    world, planner = _world(cfg), _planner(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    eps = world.generate(n, seed, "canonical")
    (out / "episodes.jsonl").write_text("".join(episode_line(e) + "\n" for e in eps))
    (out / "results.jsonl").unlink(missing_ok=True)
    (out / "results.metrics.jsonl").unlink(missing_ok=True)
    summary = world.evaluate(planner, eps, cfg.onthefly, batch_size=n, output=out / "results.jsonl",
                             viz_dir=out, progress=False)
    for line in (out / "results.jsonl").read_text().splitlines():
        r = json.loads(line)
        click.echo(f"{r['id']}: {'success' if r['success'] else 'FAIL'} in {r['steps']} steps, "
                   f"{r['replans']} plans, {r['denoiser_calls']} denoiser calls -> {out / (r['id'] + '.png')}")
    click.echo(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in summary.items()}, indent=2))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
