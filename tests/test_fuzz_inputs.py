"""Fuzzed inputs: random mutations of valid episode lines and configs. The property: never a
traceback; a bad line is one error naming its line, a good line is read, a bad config is one
``ConfigError`` line. 2,400 generated inputs per run; ``FILM_PIP_FUZZ_SCALE=N`` runs N times as many
(``python benchmarks/fuzz_inputs.py`` runs 100,000 and counts them)."""

from __future__ import annotations

import functools
import json
import os
import re
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from film_pip.config import ConfigError, load_config
from film_pip.episode_files import EpisodeError

ROOT = Path(__file__).resolve().parents[1]
SCALE = int(os.environ.get("FILM_PIP_FUZZ_SCALE", "1"))


def _settings(examples: int) -> settings:
    return settings(max_examples=examples * SCALE, deadline=None, suppress_health_check=list(HealthCheck),
                    database=None)


SETTINGS = _settings(500)

JUNK = st.one_of(st.none(), st.booleans(), st.integers(-10**9, 10**9), st.floats(allow_nan=True),
                 st.text(max_size=30), st.lists(st.integers(-50, 50), max_size=4),
                 st.dictionaries(st.text(max_size=5), st.integers(), max_size=3))


@functools.lru_cache(maxsize=None)
def _world(name: str):
    from film_pip import registry
    from film_pip.config import typed_config

    return registry.worlds.get(name)(typed_config("world", registry.worlds, {"type": name}))


def _mutated(line: dict, data) -> bytes:
    kind = data.draw(st.sampled_from(["drop", "junk", "nested", "bytes", "cut"]))
    row = json.loads(json.dumps(line))
    if kind == "drop" and row:
        row.pop(data.draw(st.sampled_from(sorted(row))))
    elif kind == "junk":
        row[data.draw(st.sampled_from(sorted(row) + ["extra"]))] = data.draw(JUNK)
    elif kind == "nested":
        key = data.draw(st.sampled_from(sorted(row)))
        if isinstance(row[key], list) and row[key]:
            row[key][data.draw(st.integers(0, len(row[key]) - 1))] = data.draw(JUNK)
        elif isinstance(row[key], dict) and row[key]:
            row[key][data.draw(st.sampled_from(sorted(row[key])))] = data.draw(JUNK)
        else:
            row[key] = data.draw(JUNK)
    raw = json.dumps(row).encode()
    if kind == "bytes":
        at = data.draw(st.integers(0, len(raw)))
        raw = raw[:at] + data.draw(st.binary(min_size=1, max_size=4)) + raw[at:]
    elif kind == "cut":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    return raw.replace(b"\n", b" ")


@functools.lru_cache(maxsize=None)
def _good_lines(name: str) -> tuple[str, ...]:
    world = _world(name)
    return tuple(world.episode_line(e) for e in world.example_episodes(2))


def _check_world_reads_fuzzed_lines(name: str, tmp_path_factory, data) -> None:
    world = _world(name)
    good = [json.loads(line) for line in _good_lines(name)]
    lines = [json.dumps(good[0]).encode(), _mutated(good[1], data), json.dumps(good[1]).encode()]
    path = tmp_path_factory.mktemp("fuzz") / "e.jsonl"
    path.write_bytes(b"\n".join(lines) + b"\n")
    items = list(world.read(path))  # must not raise, whatever the middle line holds
    assert all(isinstance(i, (EpisodeError,)) or hasattr(i, "id") for i in items)
    assert not isinstance(items[0], Exception) and not isinstance(items[-1], Exception)
    if len(items) == 3 and isinstance(items[1], Exception):
        assert re.search(r"(line 2\b|:2\b)", str(items[1])), str(items[1])  # the error names line 2


@SETTINGS
@given(data=st.data())
def test_compile_lines(tmp_path_factory, data):
    _check_world_reads_fuzzed_lines("compile", tmp_path_factory, data)


@SETTINGS
@given(data=st.data())
def test_kuka_lines(tmp_path_factory, data):
    _check_world_reads_fuzzed_lines("kuka", tmp_path_factory, data)


@SETTINGS
@given(data=st.data())
def test_alfred_lines(tmp_path_factory, data):
    _check_world_reads_fuzzed_lines("alfred_nav", tmp_path_factory, data)


CONFIG = (ROOT / "configs" / "compile-mo1g.yaml").read_text()


@_settings(600)
@given(data=st.data())
def test_fuzzed_configs_are_one_line_config_errors(tmp_path_factory, data):
    import yaml

    raw = yaml.safe_load(CONFIG)
    section = data.draw(st.sampled_from(sorted(raw)))
    if isinstance(raw[section], dict) and raw[section] and data.draw(st.booleans()):
        raw[section][data.draw(st.sampled_from(sorted(raw[section])) | st.text(max_size=6))] = data.draw(JUNK)
    else:
        raw[section] = data.draw(JUNK)
    text = yaml.safe_dump(raw).encode()
    if data.draw(st.booleans()):
        at = data.draw(st.integers(0, len(text)))
        text = text[:at] + data.draw(st.binary(min_size=1, max_size=3)) + text[at:]
    path = tmp_path_factory.mktemp("cfg") / "c.yaml"
    path.write_bytes(text)
    try:
        load_config(path)
    except ConfigError as err:
        assert str(err) and "\n" not in str(err).strip()


RECORDING = ROOT / "tests" / "data" / "recordings" / "trial_T20190907_004321_405868-0-2"


@_settings(300)
@given(data=st.data())
def test_fuzzed_recording_metadata_is_one_recording_error(tmp_path_factory, data):
    import shutil

    from adapters.replica.recording import Recording, RecordingError

    folder = tmp_path_factory.mktemp("rec") / "r"
    folder.mkdir()
    meta = json.loads((RECORDING / "episode.json").read_text())
    (folder / "episode.json").write_bytes(_mutated(meta, data))
    shutil.copy(RECORDING / "true_map.npz", folder / "true_map.npz")
    try:
        rec = Recording(folder)
    except RecordingError as err:
        assert "episode.json" in str(err) or str(folder) in str(err)
        return
    assert isinstance(rec.instance_labels, dict) and len(rec) >= 0
