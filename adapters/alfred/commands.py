"""What the ALFRED world adds to the command line: ``film-pip episodes alfred``."""

from __future__ import annotations

import sys

import click

from adapters.alfred.data import AlfredDataError, iter_trajectories
from adapters.alfred.episodes import build_episodes, write_episodes

ALFRED_ROOT_HELP = ("ALFRED data folder holding json_2.1.0/ (default: $FILM_PIP_ALFRED_ROOT, else shared/alfred "
                    "next to the checkout's folder)")


@click.command("alfred")
@click.option("--split", type=click.Choice(["train", "valid_seen", "valid_unseen"]), required=True,
              help="ALFRED split the trajectories come from")
@click.option("--alfred-root", default=None, help=ALFRED_ROOT_HELP)
@click.option("--limit", type=int, default=None, help="only the first N trajectories")
def episodes_command(split: str, alfred_root: str | None, limit: int | None) -> None:
    """One navigation episode per GotoLocation subgoal and annotation (docs/worlds.md)."""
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
