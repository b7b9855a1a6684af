"""The ``film-pip`` command line. Each subcommand takes a YAML config plus dotted overrides."""

from __future__ import annotations

import json
import logging
import os
import sys
from pathlib import Path

import click

from film_pip import registry
from film_pip.config import ConfigError, ExperimentConfig, load_config
from film_pip.episode_files import set_limits
from film_pip.world import CapabilityError, WorldDataError


def _load(config: str, overrides: tuple[str, ...]) -> ExperimentConfig:
    try:
        cfg = load_config(config, list(overrides))
    except ConfigError as err:
        raise click.ClickException(f"config error: {err}") from None
    set_limits(**cfg.limits.model_dump())
    return cfg


def _world(cfg: ExperimentConfig):
    return registry.worlds.get(cfg.world.type)(cfg.world)


def _rounded(value, digits: int = 4):
    """Figures as a person reads them (the summary file beside the results keeps every digit)."""
    if isinstance(value, float):
        return round(value, digits)
    if isinstance(value, dict):
        return {k: _rounded(v, digits) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v, digits) for v in value]
    return value


def _claim(output, cfg: ExperimentConfig, episodes: str | None = None, overwrite: bool = False) -> None:
    """A result file resumes only under the config (and episode file) that began it
    (``episode_files.claim_output``); ``--overwrite`` starts it again."""
    from film_pip.episode_files import OutputConflictError, claim_output, discard_results, file_digest

    if overwrite:
        discard_results(output)
    dumped = cfg.model_dump(mode="json", serialize_as_any=True)
    settings = {k: dumped[k] for k in ("world", "planner", "text_encoder", "onthefly")}
    if episodes is not None:
        settings["episodes_sha256"] = file_digest(episodes)
    try:
        claim_output(output, settings)
    except OutputConflictError as err:
        raise click.ClickException(str(err)) from None


def _planner(cfg: ExperimentConfig):
    from film_pip.planners import EvalPlannerError, planner_for_eval

    try:
        return planner_for_eval(cfg)
    except EvalPlannerError as err:
        raise click.ClickException(str(err)) from None


class WorldCommands(click.Group):
    """A group that also holds the registered worlds' own commands for it (``World.commands()``),
    loaded only when a command the core does not have is asked for, or for ``--help``."""

    def __init__(self, *args, world_group: str | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.world_group = world_group
        self._from_worlds: dict[str, click.Command] | None = None

    def _world_commands(self) -> dict[str, click.Command]:
        if self._from_worlds is None:
            self._from_worlds = {}
            for name in registry.worlds.names():
                try:
                    world_cls = registry.worlds.get(name)
                except Exception as err:  # noqa: BLE001 - a broken plugin must not take the CLI down
                    logging.getLogger(__name__).warning("world %r not loaded: %s", name, err)
                    continue
                for group, command in world_cls.commands():
                    if group == self.world_group:
                        self._from_worlds.setdefault(command.name, command)
        return self._from_worlds

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(self._world_commands()))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        return super().get_command(ctx, name) or self._world_commands().get(name)

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except WorldDataError as err:  # a world's missing or broken data: one line, no traceback
            raise click.ClickException(str(err).splitlines()[0]) from None


@click.group(cls=WorldCommands)
@click.version_option(package_name="film-pip", prog_name="film-pip")
@click.option("-v", "--verbose", is_flag=True, help="debug logging")
def main(verbose: bool) -> None:
    """film-pip: planning as inpainting, as a planner slot for FILM-style agents."""
    logging.basicConfig(level=logging.DEBUG if verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--resume", is_flag=True, help="continue from the run folder's latest checkpoint")
@click.option("--overwrite", is_flag=True, help="delete the run already in train.output_dir and start again")
@click.option("--num-processes", type=click.IntRange(min=1), default=1, show_default=True,
              help="train in N processes (torchrun: gloo on CPU, nccl on GPUs), each drawing train.batch_size "
                   "states from its own shard; see train.lr_scaling")
def train(config: str, overrides: tuple[str, ...], resume: bool, overwrite: bool, num_processes: int) -> None:
    """Train a PIP planner: film-pip train configs/compile-mo1g.yaml [key=value ...]"""
    from film_pip.training import RunFolderError
    from film_pip.training import train as run_training

    cfg = _load(config, overrides)
    if num_processes > 1 and "WORLD_SIZE" not in os.environ:
        import subprocess

        cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={num_processes}",
               "-m", "film_pip.cli", "train", config, *overrides] + ["--resume"] * resume + ["--overwrite"] * overwrite
        sys.exit(subprocess.call(cmd))
    try:
        if resume and overwrite:
            raise click.ClickException("--resume and --overwrite: choose one")
        final = run_training(cfg, resume=resume, log=lambda m: click.echo(m, err=True), overwrite=overwrite)
    except (CapabilityError, RunFolderError) as err:
        raise click.ClickException(str(err)) from None
    click.echo(str(final))


@main.command("eval")
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--output", required=True, type=click.Path(dir_okay=False),
              help="result JSONL, appended per episode; OUT.summary.json is written beside it")
@click.option("--viz", "viz_dir", default=None, help="write a picture of each episode's plan here")
@click.option("--quiet", is_flag=True, help="no progress bar")
@click.option("--overwrite", is_flag=True, help="start OUTPUT again instead of resuming it")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="play the episodes in N processes (chunks of eval.batch_size); one result file, the same lines")
@click.option("--ray", "ray_address", default=None, metavar="ADDRESS",
              help="send the chunks to N Ray actors at ADDRESS ('local': a Ray instance on this machine); "
                   "needs the ray extra")
def evaluate(config: str, overrides: tuple[str, ...], episodes_file: str, output: str,
             viz_dir: str | None, quiet: bool, overwrite: bool, workers: int, ray_address: str | None) -> None:
    """Run a planner over an episode file and score it."""
    cfg = _load(config, overrides)
    world, planner = _world(cfg), _planner(cfg)
    if viz_dir or cfg.eval.viz_dir:
        _require(world, "viz", "eval --viz")  # never silently draw nothing
    if Path(output).resolve() == Path(episodes_file).resolve():
        raise click.ClickException(f"--output {output} is the episode file itself; results go in another file")
    _claim(output, cfg, episodes_file, overwrite)
    if workers > 1 or ray_address:
        from film_pip.planners import EvalPlannerError
        from film_pip.sharded_eval import evaluate_sharded

        try:
            summary = evaluate_sharded(config, list(overrides), episodes_file, output, workers, ray_address,
                                       viz_dir=viz_dir or cfg.eval.viz_dir, progress=not quiet,
                                       log=lambda m: click.echo(m, err=True), planner=planner)
        except EvalPlannerError as err:
            raise click.ClickException(str(err)) from None
    else:
        summary = world.evaluate(planner, world.read(episodes_file), cfg.onthefly,
                                 batch_size=cfg.eval.batch_size, output=output,
                                 viz_dir=viz_dir or cfg.eval.viz_dir, progress=not quiet)
    click.echo(json.dumps(_rounded(summary), indent=2))
    if not summary.get("episodes") and summary.get("invalid_lines"):
        raise click.ClickException(f"{episodes_file}: none of its {summary['invalid_lines']} episode lines is a "
                                   f"{cfg.world.type} episode (each skip is above); is it another world's file?")


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--output", default=None,
              help="folder for results.jsonl (appended per episode, resumable under the same config), the "
                   "summary and the GIFs  [default: runs/<config name>]")
@click.option("--limit", type=int, default=None, help="only the first N recordings")
@click.option("--quiet", is_flag=True, help="no progress bar")
@click.option("--overwrite", is_flag=True, help="start the results folder again instead of resuming it")
def run(config: str, overrides: tuple[str, ...], output: str | None, limit: int | None, quiet: bool,
        overwrite: bool) -> None:
    """Run recorded episodes through perception -> mapping -> planner (e.g. world.type: replica)."""
    cfg = _load(config, overrides)
    world = _world(cfg)
    _require(world, "run", "run")
    output = output or str(Path("runs") / Path(config).stem)
    _claim(Path(output) / "results.jsonl", cfg, overwrite=overwrite)
    summary = world.run(_planner(cfg), output, progress=not quiet, limit=limit,
                        log=lambda m: click.echo(m, err=True), echo=click.echo)
    click.echo(json.dumps(_rounded(summary), indent=2))


@main.group(cls=WorldCommands, world_group="episodes")
def episodes() -> None:
    """Write benchmark episode files (JSON Lines on stdout), one subcommand per world."""


@main.command()
@click.argument("config")
@click.argument("overrides", nargs=-1)
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--index", type=int, default=0, show_default=True, help="which valid episode of the file (0-based)")
@click.option("--out", "out", default="plan.png", show_default=True, help="picture of the canvas and the painted plan")
def plan(config: str, overrides: tuple[str, ...], episodes_file: str, index: int, out: str) -> None:
    """Plan once for one episode, print the plan and draw it."""
    cfg = _load(config, overrides)
    world = _world(cfg)
    _require(world, "plan", "plan")
    planner = _planner(cfg)
    valid = [e for e in world.read(episodes_file) if not isinstance(e, Exception)]
    if not 0 <= index < len(valid):
        raise click.ClickException(f"--index {index}: {episodes_file} has {len(valid)} valid episodes")
    click.echo(json.dumps(world.plan_once(planner, valid[index], out)))


@main.command()
@click.argument("results", type=click.Path(exists=True, dir_okay=False))
@click.option("--episodes", "episodes_file", required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--world", "world_name", default="compile", show_default=True, help="the world the results are of")
@click.option("--out", "out_dir", default="viz", show_default=True, help="folder for one picture per episode")
@click.option("--limit", type=int, default=20, show_default=True)
@click.option("--gif", is_flag=True, help="also write an animated GIF of each episode")
def viz(results: str, episodes_file: str, world_name: str, out_dir: str, limit: int, gif: bool) -> None:
    """Draw result trajectories on their maps (no planner needed)."""
    world = _world_named(world_name)
    _require(world, "viz", "viz")
    for path in world.draw_results(results, episodes_file, out_dir, limit, gif, log=lambda m: click.echo(m, err=True)):
        click.echo(str(path))


@main.command()
@click.argument("world_name", default="compile")
@click.argument("overrides", nargs=-1)
@click.option("--setting", type=click.Choice(["mo1g", "p-mo2g"]), default=None,
              help="CompILE: the setting (the same as the override setting=...)")
@click.option("--n", "n", type=int, default=6, show_default=True, help="episodes")
@click.option("--seed", type=int, default=2026, show_default=True, help="seed of the fresh episodes")
@click.option("--out", "out_dir", default="demo", show_default=True, help="folder for pictures and results")
def demo(world_name: str, overrides: tuple[str, ...], setting: str | None, n: int, seed: int, out_dir: str) -> None:
    """A short show of a world's shipped planner: film-pip demo [WORLD] [key=value ...]"""
    overrides = tuple(f"world.{o}" for o in overrides) + ((f"world.setting={setting}",) if setting else ())
    world = _world_named(world_name, overrides)
    _require(world, "demo", "demo")
    summary = world.demo(out_dir, n, seed, echo=click.echo)
    click.echo(json.dumps(_rounded(summary, 3), indent=2))


def _require(world, capability: str, command: str) -> None:
    try:
        world.require(capability, command)
    except CapabilityError as err:
        raise click.ClickException(str(err)) from None


def _world_named(name: str, overrides: tuple[str, ...] = ()):
    """A world from its registered name and ``world.key=value`` overrides, nothing else configured."""
    from film_pip.config import apply_overrides, typed_config

    try:
        raw = apply_overrides({"world": {"type": name}}, list(overrides))
        return registry.worlds.get(name)(typed_config("world", registry.worlds, raw["world"]))
    except (ConfigError, registry.UnknownEntryError) as err:
        raise click.ClickException(f"config error: {err}") from None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
