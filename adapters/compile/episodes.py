"""The CompILE episode and result files (DESIGN.md 6.1, format 1), read and validated per line."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

FORMAT = 1


class EpisodeError(ValueError):
    """One bad episode line. The message names the line and the field."""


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

    @model_validator(mode="after")
    def _check(self) -> "Episode":
        h, w = self.size
        if h < 2 or w < 2:
            raise ValueError(f"field 'size': {list(self.size)} is too small")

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


def _describe(err: ValidationError) -> str:
    parts = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown field"
        parts.append(f"field '{loc}': {msg}" if loc else msg)
    return "; ".join(parts)


def parse_episode(line: str, lineno: int = 0) -> Episode:
    try:
        data = json.loads(line)
    except json.JSONDecodeError as err:
        raise EpisodeError(f"line {lineno}: not valid JSON ({err.msg} at column {err.colno})") from None
    if not isinstance(data, dict):
        raise EpisodeError(f"line {lineno}: an episode must be a JSON object")
    try:
        return Episode.model_validate(data)
    except ValidationError as err:
        raise EpisodeError(f"line {lineno} ({data.get('id', '?')}): {_describe(err)}") from None


def read_episodes(path: str | Path) -> Iterator[Episode | EpisodeError]:
    """Yields each line's episode, or the ``EpisodeError`` that line raised, and goes on."""
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                yield parse_episode(line, lineno)
            except EpisodeError as err:
                yield err


def episode_line(ep: Episode) -> str:
    data = ep.model_dump(mode="json")
    data["size"], data["agent"] = list(ep.size), list(ep.agent)
    return json.dumps(data)
