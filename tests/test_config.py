from pathlib import Path

import pytest
import yaml

from film_pip.config import ConfigError, dump_config, load_config

CONFIGS_DIR = Path(__file__).resolve().parent.parent / "configs"
CONFIGS = sorted(CONFIGS_DIR.glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_every_shipped_config_loads(path):
    cfg = load_config(path)
    assert cfg.world.type and cfg.planner.type


def test_there_are_configs():
    assert len(CONFIGS) >= 2


def test_unknown_top_level_key_is_named():
    with pytest.raises(ConfigError, match=r"trian: unknown key \(allowed: .*train"):
        load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["trian.max_steps=3"])


def test_unknown_planner_key_names_key_and_allowed():
    with pytest.raises(ConfigError, match=r"planner\.stepz: unknown key \(allowed: .*num_inference_steps"):
        load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["planner.stepz=10"])


def test_unknown_nested_key_in_file(tmp_path):
    raw = yaml.safe_load((CONFIGS_DIR / "compile-mo1g.yaml").read_text())
    raw["train"]["lerning_rate"] = 1.0
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"train\.lerning_rate: unknown key"):
        load_config(p)


def test_wrong_type_names_key():
    with pytest.raises(ConfigError, match=r"train\.max_steps"):
        load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["train.max_steps=lots"])


def test_unknown_planner_type_lists_registered():
    with pytest.raises(ConfigError, match=r"planner\.type: .*fmm.*oracle.*pip"):
        load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["planner.type=astar"])


def test_overrides_are_typed_and_swap_backend():
    cfg = load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["planner.num_inference_steps=10", "onthefly.replan_every=2"])
    assert cfg.planner.num_inference_steps == 10 and cfg.onthefly.replan_every == 2
    fmm = load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["planner.type=fmm"])
    assert fmm.planner.type == "fmm"
    assert not hasattr(fmm.planner, "checkpoint")


def test_malformed_override():
    with pytest.raises(ConfigError, match="key=value"):
        load_config(CONFIGS_DIR / "compile-mo1g.yaml", ["planner.type"])


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_dumped_config_keeps_every_typed_section(path, tmp_path):
    """A run folder's config.yaml must reproduce the run: world, planner and text-encoder fields too."""
    cfg = load_config(path)
    (tmp_path / "config.yaml").write_text(dump_config(cfg))
    again = load_config(tmp_path / "config.yaml")
    for section in ("world", "planner", "text_encoder"):
        assert getattr(again, section).model_dump() == getattr(cfg, section).model_dump(), section
    assert again.model_dump(serialize_as_any=True) == cfg.model_dump(serialize_as_any=True)


def test_base_is_read_first_and_overridden_key_by_key(tmp_path):
    (tmp_path / "parent.yaml").write_text((CONFIGS_DIR / "compile-mo1g.yaml").read_text())
    (tmp_path / "child.yaml").write_text("base: parent.yaml\ntrain:\n  max_steps: 7\n")
    parent, child = load_config(tmp_path / "parent.yaml"), load_config(tmp_path / "child.yaml")
    assert child.train.max_steps == 7 != parent.train.max_steps
    assert child.train.learning_rate == parent.train.learning_rate and child.model == parent.model
    (tmp_path / "orphan.yaml").write_text("base: missing.yaml\n")
    with pytest.raises(ConfigError, match="config file not found: .*missing.yaml"):
        load_config(tmp_path / "orphan.yaml")


def test_a_key_given_twice_names_its_file_and_lines(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text((CONFIGS_DIR / "compile-mo1g.yaml").read_text() + "\ntrain:\n  max_steps: 3\n")
    with pytest.raises(ConfigError, match=r"c\.yaml:\d+: key 'train' given twice in one section \(first at line \d+\)"):
        load_config(p)
    p.write_text("base: " + str(CONFIGS_DIR / "compile-mo1g.yaml") + "\ntrain:\n  max_steps: 3\n  max_steps: 4\n")
    with pytest.raises(ConfigError, match=r"c\.yaml:4: key 'max_steps' given twice"):
        load_config(p)
    # found by the fuzz benchmark: a '?' byte made a mapping a key, and a TypeError came out
    p.write_text("world:\n  type: compile\n? {a: 1}\n: 3\n")
    with pytest.raises(ConfigError, match=r"c\.yaml:3: a key must be a plain name, not a dict"):
        load_config(p)


def test_a_base_section_of_another_type_is_replaced_not_merged(tmp_path):
    (tmp_path / "c.yaml").write_text(f"base: {CONFIGS_DIR / 'compile-mo1g.yaml'}\nplanner: {{type: fmm}}\n")
    cfg = load_config(tmp_path / "c.yaml")  # the base's planner.checkpoint belonged to pip
    assert cfg.planner.type == "fmm" and cfg.world.setting == "mo1g"
    (tmp_path / "s.yaml").write_text(f"base: {CONFIGS_DIR / 'compile-mo1g.yaml'}\nplanner: {{num_inference_steps: 9}}\n")
    same = load_config(tmp_path / "s.yaml")  # no type named: merged key by key
    assert same.planner.num_inference_steps == 9 and same.planner.checkpoint == "builtin:compile-mo1g"


@pytest.mark.parametrize("content, message", [
    (b"world: {type: compile\n", r"bad\.yaml:2: not valid YAML"),
    (b"world:\n  type: compile\n  setting: \xff\n", r"bad\.yaml:3: not UTF-8 text \(byte 0xff\)"),
    (b"base: bad.yaml\n", r"bad\.yaml: base: makes a loop \(bad\.yaml -> bad\.yaml\)"),
    # PyYAML's scanner raises a plain ValueError for a code point past U+10FFFF (found by the fuzzer)
    (b"world:\n  type: compile\ntext_encoder: \"\\U00110000\"\n", r"bad\.yaml:3: not valid YAML"),
])
def test_a_broken_config_file_is_one_line_naming_file_and_line(tmp_path, content, message):
    (tmp_path / "bad.yaml").write_bytes(content)
    with pytest.raises(ConfigError, match=message) as err:
        load_config(tmp_path / "bad.yaml")
    assert "\n" not in str(err.value)
