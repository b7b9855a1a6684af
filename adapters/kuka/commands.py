"""What the Kuka world adds to the command line: ``film-pip episodes kuka`` and one plan drawn
(``film-pip plan``)."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path

import click

from adapters.kuka.canvas import label_canvas
from adapters.kuka.episodes import EpisodeError, KukaEpisode, generate_episode, read_templates
from adapters.kuka.psi import read_plan
from film_pip.types import Plan
from film_pip.viz import draw_plan


def plan_once(episode: KukaEpisode, blocks: dict, plan: Plan, picture: str | Path) -> dict:
    """A plan for the episode's opening scene, drawn, with the move psi reads from it."""
    labels, names = label_canvas(blocks)
    pick, place = read_plan(plan.path_map, plan.goal_map, blocks)
    sentences = " / ".join(episode.instructions)
    draw_plan(labels, names, picture, path_map=plan.path_map, goal_map=plan.goal_map,
              title=f"{episode.id} ({episode.task}, {episode.mode}): {sentences}\nfirst move read: {pick} -> cell {place}")
    return {"id": episode.id, "pick": pick, "place_cell": list(place), "denoiser_calls": plan.denoiser_calls,
            "seconds": round(plan.seconds, 4), "picture": str(picture)}


@click.command("kuka")
@click.option("--task", type=click.Choice(["stack", "rearrange"]), required=True,
              help="stack: one tower; rearrange: disjoint pairs")
@click.option("--mode", type=click.Choice(["single", "multi"]), required=True,
              help="single: one constraint; multi: several, each with its sentence")
@click.option("--n", "n", type=int, default=100, show_default=True, help="episodes to write")
@click.option("--seed", type=int, default=0, show_default=True, help="seed of the scenes and sentences")
@click.option("--instructions", type=click.Choice(["simple", "complex", "dev", "grammar"]), default="simple",
              show_default=True,
              help="simple: the two trained templates; complex: the held-out paraphrases (CI); dev: the "
                   "paraphrases settings are chosen on; grammar: the training grammar")
@click.option("--templates", "templates_file", type=click.Path(exists=True, dir_okay=False), default=None,
              help="your own phrasings instead: one template a line with {top} and {bottom}, drawn at random")
def episodes_command(task: str, mode: str, n: int, seed: int, instructions: str, templates_file: str | None) -> None:
    """Kuka block stacking / rearrangement episodes."""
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
