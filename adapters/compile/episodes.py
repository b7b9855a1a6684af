"""The CompILE episode and result files (docs/worlds.md, format 1), read and validated per line."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from film_pip.episode_files import LIMITS, EpisodeError, check_instruction, parse_line, read_lines

__all__ = ["Episode", "EpisodeError", "ObjectSpec", "episode_line", "parse_episode", "read_episodes"]

FORMAT = 1


class ObjectSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1)
    cell: tuple[int, int]


class Episode(BaseModel):
    model_config = ConfigDict(extra="forbid")

    format: Literal[1]
    id: str = Field(min_length=1)
    setting: Literal["mo1g", "p-mo2g"]
    size: tuple[int, int]
    agent: tuple[int, int]
    obstacles: list[tuple[int, int]]
    objects: list[ObjectSpec]
    instruction: str = Field(min_length=1)
    target: str
    reference: str | None = None
    view_radius: int | None = Field(None, ge=1)
    max_steps: int = Field(64, ge=1)

    instruction_within_limits = field_validator("instruction")(check_instruction)

    @model_validator(mode="after")
    def _check(self) -> "Episode":
        h, w = self.size
        if h < 2 or w < 2:
            raise ValueError(f"field 'size': {list(self.size)} is too small")
        if h * w > LIMITS.grid_cells:
            raise ValueError(f"field 'size': {h} x {w} is {h * w} cells; a grid may have at most "
                             f"{LIMITS.grid_cells} (limits.grid_cells)")

        def inside(field: str, cell: tuple[int, int]) -> None:
            if not (0 <= cell[0] < h and 0 <= cell[1] < w):
                raise ValueError(f"field '{field}': cell {list(cell)} is outside the {h} x {w} grid")

        inside("agent", self.agent)
        blocked = set()
        for cell in self.obstacles:
            inside("obstacles", cell)
            blocked.add(tuple(cell))
        if tuple(self.agent) in blocked:
            raise ValueError(f"field 'agent': cell {list(self.agent)} is an obstacle")
        names = set()
        for obj in self.objects:
            inside("objects", obj.cell)
            if tuple(obj.cell) in blocked:
                raise ValueError(f"field 'objects': {obj.name} at {list(obj.cell)} is on an obstacle")
            names.add(obj.name)
        if self.target not in names:
            raise ValueError(f"field 'target': {self.target!r} is not among the objects")
        if self.setting == "p-mo2g":
            if self.reference is None or self.reference not in names:
                raise ValueError(f"field 'reference': {self.reference!r} is not among the objects")
            if self.view_radius is None:
                raise ValueError("field 'view_radius': p-mo2g needs a view radius")
        return self

    def object_cell(self, name: str) -> tuple[int, int]:
        for obj in self.objects:
            if obj.name == name:
                return tuple(obj.cell)  # type: ignore[return-value]
        raise KeyError(name)


def parse_episode(line: str, lineno: int = 0) -> Episode:
    return parse_line(Episode, line, lineno)


def read_episodes(path: str | Path) -> Iterator[Episode | EpisodeError]:
    """Yields each line's episode, or the ``EpisodeError`` that line raised, and goes on."""
    return read_lines(Episode, path)


def episode_line(ep: Episode) -> str:
    data = ep.model_dump(mode="json")
    data["size"], data["agent"] = list(ep.size), list(ep.agent)
    return json.dumps(data)
