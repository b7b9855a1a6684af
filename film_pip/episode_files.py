"""JSON Lines episode files, shared by every world: one episode a line, validated line by line.

A bad line becomes an ``EpisodeError`` naming the line and the field; readers yield it and go on,
so one malformed line never stops a benchmark.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

from pydantic import BaseModel, ValidationError

M = TypeVar("M", bound=BaseModel)


class EpisodeError(ValueError):
    """One bad episode line (or an episode that cannot be built); the message names the field."""


def describe(err: ValidationError) -> str:
    parts = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        msg = "unknown field" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
        parts.append(f"field '{loc}': {msg}" if loc else msg)
    return "; ".join(parts)


def parse_line(model: type[M], line: str, lineno: int = 0) -> M:
    try:
        data = json.loads(line)
    except json.JSONDecodeError as err:
        raise EpisodeError(f"line {lineno}: not valid JSON ({err.msg} at column {err.colno})") from None
    if not isinstance(data, dict):
        raise EpisodeError(f"line {lineno}: an episode must be a JSON object")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise EpisodeError(f"line {lineno} ({data.get('id', '?')}): {describe(err)}") from None


def read_lines(model: type[M], path: str | Path) -> Iterator[M | EpisodeError]:
    """Yields each line's episode, or the ``EpisodeError`` that line raised, and goes on."""
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            if line.strip():
                try:
                    yield parse_line(model, line, lineno)
                except EpisodeError as err:
                    yield err
