"""What the replica world adds to the command line: ``film-pip record``."""

from __future__ import annotations

import click

from adapters.alfred.commands import ALFRED_ROOT_HELP
from adapters.alfred.data import AlfredDataError
from adapters.replica.record import record


@click.command("record")
@click.option("--split", type=click.Choice(["train", "valid_seen", "valid_unseen"]), required=True,
              help="ALFRED split the recorded trajectories come from")
@click.option("--n", "n", type=int, default=10, show_default=True, help="episodes to record")
@click.option("--out", "out", required=True, help="one episode folder each is written under this folder")
@click.option("--seed", type=int, default=0, show_default=True, help="which episodes are drawn")
@click.option("--max-actions", type=int, default=None, help="only experts of at most this many moves")
@click.option("--alfred-root", default=None, help=ALFRED_ROOT_HELP)
def record_command(split: str, n: int, out: str, seed: int, max_actions: int | None, alfred_root: str | None) -> None:
    """Replay ALFRED experts in pybullet replica scenes and record them (docs/formats.md)."""
    try:
        paths = record(split, n, out, seed, alfred_root, max_actions, log=lambda m: click.echo(m, err=True))
    except AlfredDataError as err:
        raise click.ClickException(str(err)) from None
    for path in paths:
        click.echo(str(path))
