"""JSON Lines episode files, shared by every world: one episode a line, validated line by line.

A bad line becomes an ``EpisodeError`` naming the line and the field; readers yield it and go on,
so one malformed line never stops a benchmark.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

M = TypeVar("M", bound=BaseModel)


@dataclass
class Limits:
    """What one episode line may hold (the config's ``limits`` section sets them for a run)."""

    instruction_chars: int = 2000  # a paragraph; far past any encoder's token window, so nothing is lost
    grid_cells: int = 512 * 512  # a grid world's map; a 10000 x 10000 one would take gigabytes per batch
    line_bytes: int = 1 << 20  # one episode line; a longer one is skipped unread


LIMITS = Limits()


def set_limits(instruction_chars: int, grid_cells: int, line_bytes: int) -> None:
    LIMITS.instruction_chars, LIMITS.grid_cells, LIMITS.line_bytes = instruction_chars, grid_cells, line_bytes


def check_instruction(text: str) -> str:
    """A pydantic field validator's body: the instruction within ``limits.instruction_chars``."""
    if len(text) > LIMITS.instruction_chars:
        raise ValueError(f"{len(text)} characters; an instruction may have at most {LIMITS.instruction_chars} "
                         "(limits.instruction_chars)")
    return text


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


def text_lines(path: str | Path) -> Iterator[tuple[int, str | None, str]]:
    """(line number, text or None, why not) for each non-blank line: a line that is not UTF-8 comes as
    None with the reason, so one bad byte costs one line, not the file."""
    with open(path, "rb") as f:
        for lineno, raw in enumerate(f, 1):
            if len(raw) > LIMITS.line_bytes:
                yield lineno, None, (f"{len(raw)} bytes, more than an episode line may hold ({LIMITS.line_bytes}, "
                                     "limits.line_bytes)")
                continue
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as err:
                yield lineno, None, f"not UTF-8 text (byte {raw[err.start]:#04x} at column {err.start + 1})"
                continue
            if line.strip():
                yield lineno, line, ""


def read_lines(model: type[M], path: str | Path) -> Iterator[M | EpisodeError]:
    """Yields each line's episode, or the ``EpisodeError`` that line raised, and goes on."""
    for lineno, line, why in text_lines(path):
        if line is None:
            yield EpisodeError(f"line {lineno}: {why}")
            continue
        try:
            yield parse_line(model, line, lineno)
        except EpisodeError as err:
            yield err


def _lines_by_id(path: Path) -> tuple[dict[str, str], int]:
    """Each whole JSON line of ``path`` by its id, and how many lines were not whole (cut by a kill)."""
    rows, broken = {}, 0
    if not path.is_file():
        return rows, broken
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if not line.endswith("\n"):
                broken += 1  # the last line, cut short
                continue
            try:
                row = json.loads(line)
                rows[row["id"]] = line
            except (json.JSONDecodeError, KeyError, TypeError):
                broken += line.strip() != ""
    return rows, broken


def repair_results(output: str | Path, log=print) -> set[str]:
    """The ids whose result line and metrics line (``OUT.metrics.jsonl``) are both whole. A line cut by a
    kill, a result whose metrics line never came, or the reverse, is dropped from the files (atomically),
    so that episode simply runs again; each repair is logged."""
    out = Path(output)
    side = metrics_path(out)
    results, cut_r = _lines_by_id(out)
    metrics, cut_m = _lines_by_id(side)
    if not side.is_file():  # a result file from before metrics files: nothing to pair it with
        return set(results)
    done = set(results) & set(metrics)
    lonely = (set(results) | set(metrics)) - done
    if cut_r or cut_m or lonely:
        log(f"repaired {out}: dropped {cut_r + cut_m} cut line(s) and {len(lonely)} result(s) without their "
            "pair; those episodes run again")
        for path, rows in ((out, results), (side, metrics)):
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text("".join(line for rid, line in rows.items() if rid in done), encoding="utf-8")
            os.replace(tmp, path)
    return done


def is_timing_field(key: str) -> bool:
    """Whether a result or summary field measures time (``planning_seconds``, ``ms_per_step``, ...): the
    fields in which two runs of the same command may differ."""
    return "seconds" in key or "wall" in key or "ms" in key.split("_")


def untimed(row: dict) -> dict:
    """``row`` without its timing fields, at every depth."""
    return {k: untimed(v) if isinstance(v, dict) else v for k, v in row.items() if not is_timing_field(k)}


def write_record(f, row: dict) -> None:
    """One whole line, flushed and fsynced: after a kill the file ends in whole lines, or one cut line
    that ``repair_results`` drops."""
    f.write(json.dumps(row) + "\n")
    f.flush()
    os.fsync(f.fileno())


def file_digest(path: str | Path) -> str:
    """sha256 of a file's bytes (an episode file a result file was made from)."""
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def metrics_path(output: Path) -> Path:
    return output.with_name(output.name.removesuffix(".jsonl") + ".metrics.jsonl")


def pending_episodes(items, output: str | Path, log) -> tuple[list, int]:
    """The episodes of ``items`` whose ids are not yet in the result file ``output`` (so a killed run
    resumes where it stopped), and how many items were ``EpisodeError``s; each of those is logged."""
    out = Path(output)
    done = repair_results(out, log)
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
    side = metrics_path(out)
    episodes, invalid = pending_episodes(items, out, log)
    with open(out, "a") as res_f, open(side, "a") as side_f:
        for ep in tqdm(episodes, desc="episodes", disable=not progress, dynamic_ncols=True):
            try:
                result, metrics = play_one(ep)
            except EpisodeError as err:
                invalid += 1
                log(f"skipped {ep.id}: {err}")
                continue
            write_record(res_f, result)
            write_record(side_f, metrics)
    summary = summarize(out, side)
    summary["invalid_lines"] = invalid
    out.with_suffix(".summary.json").write_text(json.dumps(summary, indent=2))
    return summary


class OutputConflictError(ValueError):
    """A result file that holds another configuration's results; resuming into it would mix the two."""


def _first_difference(a: Any, b: Any, path: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        # a section's type first: another planner type is the difference, not its settings' defaults
        for key in sorted(set(a) | set(b), key=lambda k: (k != "type", k)):
            found = _first_difference(a.get(key), b.get(key), f"{path}.{key}" if path else str(key))
            if found:
                return found
        return None
    return None if a == b else f"{path} is {json.dumps(a)} there, {json.dumps(b)} here"


def stamp_path(output: Path) -> Path:
    return output.with_name(output.name.removesuffix(".jsonl") + ".config.json")


def discard_results(output: str | Path) -> None:
    """``--overwrite``: remove a result file with its metrics, summary and config stamp."""
    out = Path(output)
    for path in (out, metrics_path(out), stamp_path(out), out.with_name(out.name.removesuffix(".jsonl") + ".summary.json")):
        path.unlink(missing_ok=True)


def claim_output(output: str | Path, settings: dict) -> None:
    """Bind the result file ``output`` to the settings that produce it (``OUT.config.json``). A rerun
    with the same settings resumes; one with other settings is refused, naming the first key that
    differs, so that two configurations' results are never mixed under one summary."""
    out = Path(output)
    stamp = stamp_path(out)
    if stamp.is_file():
        try:
            before = json.loads(stamp.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            before = None
        if before is not None and (diff := _first_difference(before, settings)) is not None:
            raise OutputConflictError(f"{out} holds the results of another config ({diff}): pass another "
                                      "--output, or --overwrite to start it again")
    elif out.is_file() and out.stat().st_size > 0:
        raise OutputConflictError(f"{out} holds results of an unknown config (no {stamp.name} beside it): pass "
                                  "another --output, or --overwrite to start it again")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = stamp.with_name(stamp.name + ".tmp")
    tmp.write_text(json.dumps(settings, indent=1, sort_keys=True), encoding="utf-8")
    os.replace(tmp, stamp)
