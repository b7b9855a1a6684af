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


def pending_episodes(items, output: str | Path, log) -> tuple[list, int]:
    """The episodes of ``items`` whose ids are not yet in the result file ``output`` (so a killed run
    resumes where it stopped), and how many items were ``EpisodeError``s; each of those is logged."""
    out = Path(output)
    done = {json.loads(line)["id"] for line in out.read_text().splitlines() if line.strip()} if out.is_file() else set()
    if done:
        log(f"resuming: {len(done)} episodes already in {out}")
    episodes, invalid = [], 0
    for item in items:
        if isinstance(item, Exception):
            invalid += 1
            log(f"skipped: {item}")
        elif item.id not in done:
            episodes.append(item)
    return episodes, invalid


def evaluate_episodes(items, output: str | Path, play_one, summarize, *, progress: bool = True, log=None) -> dict:
    """The evaluation loop every world shares: skip episodes already in ``output``, play the rest,
    append each one's result line to ``output`` and its extra figures to ``OUT.metrics.jsonl``,
    flushed as they come (nothing is lost when a run is killed), then write ``OUT.summary.json``.

    ``play_one(episode)`` returns (result line, metrics line), or raises ``EpisodeError`` to skip it;
    ``summarize(results_path, metrics_path)`` makes the summary."""
    import sys

    from tqdm.auto import tqdm

    log = log or (lambda m: print(m, file=sys.stderr))
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    side = out.with_suffix(".metrics.jsonl")
    episodes, invalid = pending_episodes(items, out, log)
    with open(out, "a") as res_f, open(side, "a") as side_f:
        for ep in tqdm(episodes, desc="episodes", disable=not progress, dynamic_ncols=True):
            try:
                result, metrics = play_one(ep)
            except EpisodeError as err:
                invalid += 1
                log(f"skipped {ep.id}: {err}")
                continue
            res_f.write(json.dumps(result) + "\n")
            res_f.flush()
            side_f.write(json.dumps(metrics) + "\n")
            side_f.flush()
    summary = summarize(out, side)
    summary["invalid_lines"] = invalid
    out.with_suffix(".summary.json").write_text(json.dumps(summary, indent=2))
    return summary
