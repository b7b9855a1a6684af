"""``planner.type=expert`` in the ALFRED world: replay the episode's expert actions, then Stop."""

from __future__ import annotations

from typing import Literal

from film_pip.config import TypedConfig


class ExpertConfig(TypedConfig):
    type: Literal["expert"] = "expert"


class ExpertReplay:
    """The upper bound of the ALFRED navigation table; only the ALFRED world can play it."""

    config_class = ExpertConfig
    replays_expert = True

    def __init__(self, config: ExpertConfig | None = None, **_: object):
        self.config = config or ExpertConfig()

    def reset(self, episode_info=None) -> None:
        """Stateless: the world feeds the expert's actions itself."""
