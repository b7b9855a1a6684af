"""The World contract: what a world offers the CLI and the trainer, declared rather than probed.

A world is registered under ``film_pip.worlds`` (one entry-point line) and subclasses ``World``. It
must read its episode files and evaluate a planner on them; everything else is a capability it
declares in ``capabilities`` and implements by overriding the method of the same row:

============  =========================================================================
capability    method
============  =========================================================================
generate      ``generate(n, seed)``: fresh episodes
training_set  ``training_set(data, log)``: expert states for ``film-pip train``
quick_eval    ``quick_eval(planner, n, seed, otf)``: the learning curve's figures
plan          ``plan_once(planner, episode, picture)``: one plan, drawn (``film-pip plan``)
viz           ``draw_results(results, episodes, out_dir, limit, gif, log)`` (``film-pip viz``)
run           ``run(planner, output, ...)``: recorded episodes (``film-pip run``)
train         ``train(cfg, resume, log, progress)``: a part of the world (``train.target: world``)
demo          ``demo(out_dir, n, seed, echo)``: a short show on embedded defaults (``film-pip demo``)
expert_rollouts ``expert_rollouts(data, log)``: (request, expert move) sequences, the offline-RL data
pick_place_rollouts ``pick_place_rollouts(data, log)``: (request, object picked, object placed on or None for
              the table) sequences, the pick-and-place baselines' data, over ``pick_place_objects()``
============  =========================================================================

A world also adds its own subcommands (``film-pip episodes <world>``, ``film-pip record``) through
``commands()``. ``check_world`` (``film_pip.world_checker``) exercises every declared capability on a
tiny input, as Gymnasium's ``check_env`` does for an environment.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, ClassVar

from pydantic import BaseModel

CAPABILITIES = {
    "generate": "generate", "training_set": "training_set", "quick_eval": "quick_eval", "plan": "plan_once",
    "viz": "draw_results", "run": "run", "train": "train", "demo": "demo",
    "expert_rollouts": "expert_rollouts", "pick_place_rollouts": "pick_place_rollouts",
}


class CapabilityError(RuntimeError):
    """A command asked a world for something it does not offer; the message says what it offers."""


class WorldDataError(ValueError):
    """A world's data (a dataset folder, a recording) is missing or unusable; the message names the
    file or folder and how to point the world at it. The CLI shows it as one line."""


class World(ABC):
    name: ClassVar[str]
    config_class: ClassVar[type[BaseModel]]
    capabilities: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, config: BaseModel | None = None):
        self.config = config or self.config_class()

    # -- what every world does ------------------------------------------------------------------
    @abstractmethod
    def read(self, path: str | Path) -> Iterator[Any]:
        """Each line's episode, or the ``EpisodeError`` that names its line and field, in order."""

    @abstractmethod
    def evaluate(self, planner, items: Iterable[Any], otf=None, *, output: str | Path, progress: bool = True,
                 log: Callable[[str], None] | None = None, **options: Any) -> dict:
        """Play every episode not yet in ``output``, append one result line each, return the summary."""

    def reference_planner(self):
        """A planner that needs no checkpoint (an oracle or the expert), for checks and examples."""
        raise CapabilityError(f"world {self.name!r} names no reference planner")

    def example_episodes(self, n: int) -> list:
        """A few valid episodes for ``check_world``; by default freshly generated."""
        return list(self.generate(n, 0))[:n]

    # -- capabilities: override the method and declare its name ----------------------------------
    def offers(self, capability: str) -> bool:
        return capability in self.capabilities

    def require(self, capability: str, command: str | None = None) -> None:
        if capability not in self.capabilities:
            offered = ", ".join(sorted(self.capabilities)) or "nothing beyond episodes and eval"
            what = f"film-pip {command}" if command else capability
            raise CapabilityError(f"world {self.name!r} does not support {what} (it offers: {offered})")

    def episode_line(self, episode: Any) -> str:
        """One episode as a line of its file (no newline); ``read`` reads it back."""
        raise CapabilityError(f"world {self.name!r} writes no episode lines")

    def generate(self, n: int, seed: int) -> list:
        self.require("generate")
        return []

    def training_set(self, data, log: Callable[[str], None] = print):
        self.require("training_set", "train")

    def quick_eval(self, planner, n: int, seed: int, otf=None) -> dict:
        self.require("quick_eval")
        return {}

    def plan_once(self, planner, episode: Any, picture: str | Path) -> dict:
        self.require("plan", "plan")
        return {}

    def draw_results(self, results: str | Path, episodes: str | Path, out_dir: str | Path, limit: int = 20,
                     gif: bool = False, log: Callable[[str], None] = print) -> list[Path]:
        self.require("viz", "viz")
        return []

    def run(self, planner, output: str | Path, **options: Any) -> dict:
        self.require("run", "run")
        return {}

    def expert_rollouts(self, data, log: Callable[[str], None] = print) -> Iterator[list]:
        raise CapabilityError(f"world {self.name!r} exports no expert rollouts")

    def pick_place_rollouts(self, data, log: Callable[[str], None] = print) -> Iterator[list]:
        raise CapabilityError(f"world {self.name!r} exports no pick-and-place rollouts")

    def pick_place_objects(self) -> list[str]:
        """The objects a pick-and-place move can take, as the label names the planner sees."""
        raise CapabilityError(f"world {self.name!r} names no pick-and-place objects")

    def train(self, cfg, resume: bool = False, log: Callable[[str], None] = print, progress: bool = True) -> Path:
        self.require("train", "train (train.target: world)")
        return Path()

    def demo(self, out_dir: str | Path, n: int, seed: int, echo: Callable[[str], None] = print) -> dict:
        self.require("demo", "demo")
        return {}

    @classmethod
    def commands(cls) -> list:
        """The world's own click commands, as (group or None, command): ``("episodes", cmd)`` becomes
        ``film-pip episodes <cmd.name>``, ``(None, cmd)`` a top-level ``film-pip <cmd.name>``."""
        return []


def declared_but_missing(world_cls: type[World]) -> list[str]:
    """Capabilities a class declares without overriding their method, and methods it overrides
    without declaring them: both are mistakes ``check_world`` reports."""
    problems = []
    for capability, method in CAPABILITIES.items():
        overridden = getattr(world_cls, method) is not getattr(World, method)
        declared = capability in world_cls.capabilities
        if declared and not overridden:
            problems.append(f"declares {capability!r} but does not override {method}()")
        if overridden and not declared:
            problems.append(f"overrides {method}() but does not declare {capability!r}")
    unknown = set(world_cls.capabilities) - set(CAPABILITIES)
    problems += [f"declares an unknown capability {c!r} (known: {', '.join(CAPABILITIES)})" for c in sorted(unknown)]
    return problems
