"""Validated YAML experiment configs with dotted command-line overrides.

One YAML file describes one runnable experiment. Sections that select a registered entry carry a
``type:`` tag and that entry's own fields (LeRobot-style type-tagged configs). Every key is
checked: an unknown key or a wrong type is an error naming the key and the allowed keys.

Overrides use dots: ``planner.type=fmm planner.num_inference_steps=10``. Values are parsed as
YAML scalars, so ``10`` is an int, ``true`` a bool and ``[16, 16]`` a list. When an override
changes a section's ``type``, the file's other keys in that section belonged to the old type; they
are dropped with a logged notice and only the command line's keys for that section are kept.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from film_pip import registry
from film_pip.shipped import shipped_path

logger = logging.getLogger(__name__)


class ConfigError(ValueError):
    """A config file or override that does not validate. The message names each bad key."""


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", protected_namespaces=())


class TypedConfig(StrictModel):
    """Base of every section that selects a registry entry with ``type:``."""

    type: str


class OnTheFlyConfig(StrictModel):
    """Algorithm 1: execute a prefix of the plan, observe, replan."""

    shots: int | None = Field(
        None, ge=1, description="n-shot planning (n plans, each executed to its end); null = on the fly"
    )
    replan_every: int = Field(1, ge=1, description="steps executed between replans")
    trigger: Literal["always", "changed"] = Field(
        "always",
        description="'always' replans every replan_every steps; 'changed' only when the observation "
        "changed what matters (target seen, new obstacle on the route) or the route ran out",
    )
    cold_on_target_seen: bool = Field(
        True, description="replan from noise, not warm, on the step that first reveals the target"
    )
    retries: int = Field(
        2, ge=0, description="fresh replans (from noise) allowed when a plan gives no move before stopping"
    )


class EvalConfig(StrictModel):
    batch_size: int = Field(64, ge=1, description="episodes run in lockstep; their plans are batched")
    seed: int | None = Field(None, description="seeds the planner's sampler for `eval` and `run` in place of "
                             "planner.seed (null: planner.seed); a planner that draws nothing refuses it")
    viz_dir: str | None = None


class LimitsConfig(StrictModel):
    """What one episode line may hold; a line past a limit is reported and skipped, and the run goes on."""

    instruction_chars: int = Field(2000, ge=1, description="characters in one instruction")
    grid_cells: int = Field(512 * 512, ge=4, description="cells in a grid world's map (height x width)")
    line_bytes: int = Field(1 << 20, ge=64, description="bytes in one episode line")


class DataConfig(StrictModel):
    episodes: int = Field(20000, ge=1, description="training episodes drawn from the world's generator")
    episodes_file: str | None = Field(None, description="train on a JSONL episode file instead")
    seed: int = 1
    states_per_episode: int = Field(1, ge=1, description="training states sampled along each expert path")
    offpath_states: int = Field(
        0, ge=0, description="extra states per episode off the expert's own (a short random detour in the "
        "grid worlds, one wrong pick-and-place in Kuka's multi mode), labelled with the expert's way on from "
        "there (counters on-the-fly drift)")
    max_detour: int = Field(4, ge=1, description="longest random detour of an off-path state")
    phrasings: Literal["train", "heldout", "canonical"] = "train"
    instruction_grammar: float = Field(
        0.0, ge=0.0, le=1.0, description="share of the training sentences drawn from the world's instruction "
        "grammar (synonyms, both argument orders, commands, statements, questions, fillers) instead of its "
        "templates; no sentence of an evaluation set is ever drawn (Kuka)")


class TrainStage(StrictModel):
    """One stage of a curriculum: ``steps`` steps on its own training data, drawn from the config's world
    and data sections with these keys changed (e.g. single-mode Kuka episodes before the full mix)."""

    steps: int = Field(ge=1, description="training steps of this stage")
    world: dict[str, Any] = Field(default_factory=dict, description="world keys that differ in this stage")
    data: dict[str, Any] = Field(default_factory=dict, description="data keys that differ in this stage")


class TrainConfig(StrictModel):
    output_dir: str = "runs/pip"
    target: Literal["planner", "world"] = Field(
        "planner", description="'world': the world trains its own learned part (e.g. the replica's detector)")
    max_steps: int = Field(1500, ge=0, description="the UNet's steps (0: only train.phrasing_reader_steps)")
    batch_size: int = Field(64, ge=1)
    learning_rate: float = Field(1e-3, gt=0)
    warmup_steps: int = Field(100, ge=0)
    weight_decay: float = 0.0
    ema_decay: float = Field(0.999, ge=0, lt=1)
    positive_weight: float = Field(
        4.0, ge=0, description="extra loss weight on path/goal cells, which are sparse"
    )
    timestep_bias: Literal["none", "later", "earlier"] = Field(
        "none", description="draw the noisiest ('later') or the least noisy timesteps more often, as in "
        "diffusers' SDXL training example")
    timestep_bias_multiplier: float = Field(
        1.0, gt=0, description="how much more often the biased timesteps are drawn")
    timestep_bias_portion: float = Field(
        0.25, gt=0, le=1, description="the share of the timesteps that timestep_bias favours")
    reader_pretrain_steps: int = Field(
        0, ge=0, description="first train the text reader alone this many steps to tell, token by token, the "
        "words whose role the world labelled (Kuka: which colour is the top cube), from its own constraint; "
        "then the planner trains as usual, reader included (needs model.text_reader_layers)")
    phrasing_reader_steps: int = Field(
        0, ge=0, description="before the UNet's steps, train the phrasing reader alone this many steps to "
        "write, for each training instruction, the world's canonical phrasing of the same constraints "
        "(needs model.phrasing_reader_layers and a world that gives canonical phrasings)")
    freeze: list[str] = Field(
        default_factory=list, description="parts of the model whose weights the UNet's steps leave as they are, "
        "e.g. [unet] to fine-tune only the canvas projection (the phrasing reader never takes the UNet's "
        "loss: it writes word pieces)")
    phrasing_reader_batch_size: int = Field(64, ge=1)
    phrasing_reader_learning_rate: float = Field(5e-4, gt=0)
    regression_warmup_steps: int = Field(
        0, ge=0, description="train the first N steps with the regression objective (the plan from zeros at "
        "the noisiest timestep), then diffusion: the network learns to read the instruction first")
    instruction_dropout: float = Field(
        0.0, ge=0, lt=1, description="share of the training states whose instruction is replaced by the empty "
        "one, so the planner also learns an unconditional plan (classifier-free guidance, planner.guidance_scale)")
    checkpoint_every: int = Field(250, ge=1)
    eval_every: int = Field(0, ge=0, description="steps between held-out SR checks (0 = off)")
    eval_episodes: int = Field(128, ge=1)
    log_every: int = Field(25, ge=1)
    seed: int = 0
    init_from: str | None = Field(
        None, description="start from this checkpoint's weights (a folder or builtin:NAME); same architecture"
    )
    stages: list[TrainStage] = Field(
        default_factory=list, description="a curriculum in one run: these stages train first, in order, each "
        "on its own data; the steps left up to max_steps train on the config's own world and data")
    num_threads: int | None = None
    mixed_precision: Literal["no", "bf16", "fp16"] = "no"
    lr_scaling: Literal["linear", "none"] = Field(
        "linear", description="with N processes (film-pip train --num-processes N, or accelerate launch) each "
        "draws batch_size states from its own shard of the data, so the effective batch is N x batch_size; "
        "'linear' multiplies learning_rate by N (Goyal et al. 2017), 'none' keeps it")


class PIPModelSection(StrictModel):
    """The UNet architecture and diffusion settings that ``film-pip train`` builds."""

    block_out_channels: list[int] = [32, 64, 128]
    down_block_types: list[str] = ["CrossAttnDownBlock2D", "CrossAttnDownBlock2D", "DownBlock2D"]
    up_block_types: list[str] = ["UpBlock2D", "CrossAttnUpBlock2D", "CrossAttnUpBlock2D"]
    layers_per_block: int = 1
    attention_head_dim: int = 4
    norm_num_groups: int = 32
    cross_attention_dim: int | None = Field(
        None, description="null = the text encoder's width; larger values project the tokens (paper: 1024)"
    )
    prediction_type: Literal["epsilon", "sample", "v_prediction"] = "sample"
    num_train_timesteps: int = 100
    beta_schedule: str = "squaredcos_cap_v2"
    goal_channel: bool = Field(True, description="False = the 'PIP - g' ablation")
    map_input: Literal["canvas", "vector"] = Field(
        "canvas", description="'vector' = the 'PIP - o' ablation: the map as one condensed token"
    )
    canvas_channels: int | None = Field(
        None, ge=1, description="null = the label width; n = a learned projection of the label table to n channels"
    )
    canvas_scale: float | None = Field(
        None, description="multiplier on the label embeddings; null = sqrt(C), unit RMS per cell"
    )
    token_scale: float = Field(
        1.0, gt=0, description="multiplier on the instruction's token embeddings; one-hot tokens have unit "
        "norm, so sqrt(vocabulary size) puts them on the canvas' unit RMS per channel"
    )
    token_center: bool = Field(
        False, description="subtract the mean token of the training instructions (kept in the checkpoint): "
        "sentences from one template share most of their embedding, and what tells them apart is the rest"
    )
    token_whiten: float | None = Field(
        None, gt=0, description="after centring, whiten the tokens over the training instructions' tokens "
        "(ZCA with this ridge, as a fraction of the largest variance; kept in the checkpoint), rescaled to the "
        "centred tokens' RMS: in the canonical Kuka sentences 14 % of the centred energy tells the colours "
        "apart, 47 % at ridge 0.01 (needs token_center)"
    )
    label_center: bool = Field(
        False, description="subtract the mean label embedding of the training vocabulary (kept in the "
        "checkpoint) before scaling: 'red cube' and 'green cube' share most of a sentence embedding"
    )
    sentence_tokens: bool = Field(
        False, description="encode each sentence of an instruction on its own and join their tokens: a "
        "sentence's words then carry no context from the others (one constraint per sentence stays one "
        "reading), and the order of the sentences is no longer in what the planner reads"
    )
    objective: Literal["diffusion", "regression"] = Field(
        "diffusion", description="'regression' = the BC baseline: the same network maps the canvas and the "
        "instruction to the plan in one pass, from no noise (needs prediction_type: sample)"
    )
    text_film: bool = Field(
        False, description="also scale and shift every ResNet block by the instruction's mean token "
        "(diffusers' projection class embedding with scale_shift): a multiplicative path that binds roles"
    )
    text_reader_layers: int = Field(
        0, ge=0, description="a small trained transformer over the frozen encoder's token states, before the "
        "cross-attention: which cube is the top one depends on words around it ('under', 'supports'), and "
        "no single token state of MiniLM or MPNet says so (benchmarks/kuka_text_probe.py); 0 = none"
    )
    text_reader_width: int = Field(128, ge=8, description="width of the text reader's tokens (the UNet's cross-attention width)")
    text_reader_heads: int = Field(4, ge=1)
    phrasing_reader_layers: int = Field(
        0, ge=0, description="a trained reader that writes, for each sentence said, the world's canonical "
        "phrasing of the same constraint, which the UNet reads (train.phrasing_reader_steps; "
        "film_pip/models/modeling_phrasing.py); 0 = none")
    phrasing_reader_width: int = Field(256, ge=8)
    phrasing_reader_heads: int = Field(4, ge=1)

    @model_validator(mode="after")
    def _regression_predicts_the_plan(self) -> "PIPModelSection":
        if self.objective == "regression" and self.prediction_type != "sample":
            raise ValueError("model.objective: regression predicts the plan itself; set model.prediction_type: sample")
        return self

    @model_validator(mode="after")
    def _whitening_follows_centring(self) -> "PIPModelSection":
        if self.token_whiten is not None and not self.token_center:
            raise ValueError("model.token_whiten: whitening follows the centring; set model.token_center: true")
        return self


class ExperimentConfig(StrictModel):
    world: TypedConfig
    planner: TypedConfig
    text_encoder: TypedConfig = Field(default_factory=lambda: {"type": "minilm"}, validate_default=True)
    model: PIPModelSection = Field(default_factory=PIPModelSection)
    train: TrainConfig = Field(default_factory=TrainConfig)
    data: DataConfig = Field(default_factory=DataConfig)
    onthefly: OnTheFlyConfig = Field(default_factory=OnTheFlyConfig)
    eval: EvalConfig = Field(default_factory=EvalConfig)
    limits: LimitsConfig = Field(default_factory=LimitsConfig)

    @model_validator(mode="after")
    def _stages_fit(self) -> "ExperimentConfig":
        if self.train.stages and sum(st.steps for st in self.train.stages) >= self.train.max_steps:
            raise ValueError("train.stages: their steps must leave some of train.max_steps for the final stage")
        for k in range(len(self.train.stages)):
            stage_config(self, k)  # each stage's world and data must validate
        return self

    @field_validator("world", mode="before")
    @classmethod
    def _world(cls, value: Any) -> BaseModel:
        return typed_config("world", registry.worlds, value)

    @field_validator("planner", mode="before")
    @classmethod
    def _planner(cls, value: Any) -> BaseModel:
        return typed_config("planner", registry.planners, value)

    @field_validator("text_encoder", mode="before")
    @classmethod
    def _text_encoder(cls, value: Any) -> BaseModel:
        return typed_config("text_encoder", registry.text_encoders, value)


def stage_config(cfg: ExperimentConfig, k: int) -> ExperimentConfig:
    """The config that stage ``k`` of ``train.stages`` trains on: the world and data sections changed."""
    stage = cfg.train.stages[k]
    world = {**cfg.world.model_dump(mode="json"), **stage.world}
    data = {**cfg.data.model_dump(mode="json"), **stage.data}
    world_cfg = typed_config(f"train.stages[{k}].world", registry.worlds, world)
    try:
        data_cfg = DataConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format(err, prefix=f"train.stages[{k}].data", model=DataConfig)) from None
    return cfg.model_copy(update={"world": world_cfg, "data": data_cfg})


def typed_config(section: str, reg: registry.Registry, value: Any) -> BaseModel:
    """Validate a ``type:``-tagged section against the config class of the entry it names."""
    if isinstance(value, BaseModel):
        return value
    if not isinstance(value, dict) or not isinstance(value.get("type"), str):
        raise ConfigError(f"{section}: needs a 'type' (one of: {', '.join(reg.names())})")
    try:
        cls = reg.get(value["type"])
    except registry.UnknownEntryError as err:
        raise ConfigError(f"{section}.type: {err}") from None
    try:
        return cls.config_class.model_validate(value)
    except ValidationError as err:
        raise ConfigError(_format(err, prefix=section, model=cls.config_class)) from None


def _allowed(model: type[BaseModel] | None, loc: tuple) -> list[str]:
    for part in loc[:-1]:
        if model is None:
            return []
        field = model.model_fields.get(str(part))
        ann = getattr(field, "annotation", None)
        model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return sorted(model.model_fields) if model is not None else []


def _format(err: ValidationError, prefix: str = "", model: type[BaseModel] | None = None) -> str:
    lines = []
    for e in err.errors():
        loc = tuple(e["loc"])
        # a key with odd characters is quoted, so that the error stays one line
        key = ".".join(str(p) if str(p).isprintable() else repr(str(p)) for p in ((prefix,) if prefix else ()) + loc)
        if e["type"] == "extra_forbidden":
            allowed = _allowed(model, loc)
            lines.append(f"{key}: unknown key (allowed: {', '.join(allowed)})")
        elif e["type"] == "value_error" and isinstance(e.get("ctx", {}).get("error"), ConfigError):
            lines.append(str(e["ctx"]["error"]))
        else:
            lines.append(f"{key}: {e['msg']} (got {e.get('input')!r})")
    return "; ".join(lines)


def parse_overrides(overrides: list[str]) -> list[tuple[list[str], Any]]:
    parsed = []
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r}: expected key=value, e.g. planner.type=fmm")
        key, raw = item.split("=", 1)
        try:
            value = yaml.safe_load(raw) if raw != "" else None
        except (yaml.YAMLError, ValueError):  # ValueError: a "\U" escape past U+10FFFF
            value = raw
        parsed.append((key.strip().split("."), value))
    return parsed


def apply_overrides(raw: dict, overrides: list[str]) -> dict:
    parsed = parse_overrides(overrides)
    for path, value in parsed:  # a changed type resets its section first
        if len(path) == 2 and path[1] == "type" and isinstance(raw.get(path[0]), dict):
            old = raw[path[0]].get("type")
            if old != value:
                dropped = sorted(k for k in raw[path[0]] if k != "type")
                if dropped:
                    logger.warning(
                        "%s.type=%s replaces %s: the file's %s settings (%s) are not used",
                        path[0], value, old, old, ", ".join(dropped),
                    )
                raw[path[0]] = {"type": value}
    for path, value in parsed:
        node = raw
        for part in path[:-1]:
            if node.get(part) is None:
                node[part] = {}
            if not isinstance(node[part], dict):
                raise ConfigError(f"override {'.'.join(path)}: {part!r} is not a section")
            node = node[part]
        node[path[-1]] = value
    return raw


def _merge(base: dict, over: dict, top: bool = True) -> dict:
    out = dict(base)
    for key, value in over.items():
        if (top and isinstance(value, dict) and isinstance(out.get(key), dict)
                and "type" in value and value["type"] != out[key].get("type")):
            out[key] = value  # another type: the base's settings of this section belonged to the old one
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value, top=False)
        else:
            out[key] = value
    return out


def read_config_file(path: Path, _chain: tuple[Path, ...] = ()) -> dict:
    """A YAML config as a dict; ``base: OTHER.yaml`` (beside it) is read first and this file's keys override
    it, section by section (a section that names another ``type`` replaces the base's whole)."""
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    if path.resolve() in _chain:
        raise ConfigError(f"{path}: base: makes a loop ({' -> '.join(p.name for p in _chain + (path.resolve(),))})")
    raw = _read_yaml(path) or {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: the top level must be a mapping")
    if "base" in raw:
        raw = _merge(read_config_file(path.parent / str(raw.pop("base")), _chain + (path.resolve(),)), raw)
    return raw


class _UniqueKeyLoader(yaml.SafeLoader):
    """A YAML key given twice in one mapping is an error, not the later value silently winning."""

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                hash(key)
            except TypeError:
                raise ConfigError(f"{self.name}:{key_node.start_mark.line + 1}: a key must be a plain name, not "
                                  f"a {type(key).__name__}") from None
            if key in seen:
                raise ConfigError(f"{self.name}:{key_node.start_mark.line + 1}: key {key!r} given twice in one "
                                  f"section (first at line {seen[key]})")
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


def _read_yaml(path: Path):
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        line = path.read_bytes()[: err.start].count(b"\n") + 1
        raise ConfigError(f"{path}:{line}: not UTF-8 text (byte {err.object[err.start]:#04x})") from None
    loader = None
    try:
        loader = _UniqueKeyLoader(text)  # reads the first characters already: may raise a ReaderError
        loader.name = str(path)
        return loader.get_single_data()
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        if mark is not None:
            where = f"{path}:{mark.line + 1}"
        elif isinstance(getattr(err, "position", None), int):
            where = f"{path}:{text[: err.position].count(chr(10)) + 1}"
        else:
            where = str(path)
        why = getattr(err, "problem", None) or getattr(err, "reason", None) or str(err).splitlines()[0]
        raise ConfigError(f"{where}: not valid YAML ({why})") from None
    except ConfigError:
        raise
    except ValueError as err:  # PyYAML's scanner lets chr() fail on a "\U" escape past U+10FFFF
        line = loader.get_mark().line + 1 if loader is not None else 1
        raise ConfigError(f"{path}:{line}: not valid YAML ({err})") from None
    finally:
        if loader is not None:
            loader.dispose()


def load_config(path: str | Path | None = None, overrides: list[str] | None = None,
                raw: dict | None = None) -> ExperimentConfig:
    """Read a YAML file (or a dict), apply dotted overrides and validate everything."""
    if raw is None:
        if path is None:
            raise ConfigError("no config given")
        raw = read_config_file(shipped_path(path))
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: the top level must be a mapping")
    raw = apply_overrides(raw, overrides or [])
    try:
        return ExperimentConfig.model_validate(raw)
    except ValidationError as err:
        raise ConfigError(_format(err, model=ExperimentConfig)) from None


def dump_config(cfg: ExperimentConfig) -> str:
    # serialize_as_any: the typed sections (world, planner, text encoder) are subclasses of the field's
    # declared type; without it only their ``type`` would be written
    return yaml.safe_dump(cfg.model_dump(mode="json", serialize_as_any=True), sort_keys=False)
