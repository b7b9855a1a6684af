"""``planner.type=expert``: the world plays its own expert (ALFRED: the episode's expert actions, then
Stop; Kuka: the scripted IK pick-and-place)."""

from __future__ import annotations

from typing import Literal

from film_pip.config import TypedConfig


class ExpertConfig(TypedConfig):
    type: Literal["expert"] = "expert"


class ExpertReplay:
    """The upper bound row; a world that has an expert (ALFRED, Kuka) plays it when it sees
    ``replays_expert``."""

    config_class = ExpertConfig
    replays_expert = True

    def __init__(self, config: ExpertConfig | None = None, **_: object):
        self.config = config or ExpertConfig()

    def reset(self, episode_info=None) -> None:
        """Stateless: the world feeds the expert's actions itself."""
