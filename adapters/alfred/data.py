"""Reading ALFRED's own files: ``traj_data.json`` (full or stripped) and the floor-plan layouts.

The data root is one configurable path. By default it is the folder ``shared/alfred`` next to the checkout's folder;
``FILM_PIP_ALFRED_ROOT`` or an explicit argument overrides it. Nothing is copied into the project.
A bad or incomplete file raises ``AlfredDataError`` naming the file and the field.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from film_pip.world import WorldDataError

SPLITS = ("train", "valid_seen", "valid_unseen", "tests_seen", "tests_unseen")
_CHECKOUT = Path(__file__).resolve().parents[2]


class AlfredDataError(WorldDataError):
    """A file of the ALFRED data that cannot be used; the message names the file and the field."""


def default_root() -> Path:
    env = os.environ.get("FILM_PIP_ALFRED_ROOT")
    return Path(env) if env else _CHECKOUT.parent / "shared" / "alfred"


def resolve_root(root: str | Path | None = None) -> Path:
    path = Path(root) if root else default_root()
    if not (path / "json_2.1.0").is_dir():
        raise AlfredDataError(
            f"{path}: no ALFRED data here (expected json_2.1.0/); point at it with world.alfred_root=DIR (a "
            "config key), --alfred-root DIR (episodes, record) or FILM_PIP_ALFRED_ROOT")
    return path


@dataclass(frozen=True)
class ObjectId:
    """ALFRED's ``Type|x|y|z`` object id, with the position it encodes (metres)."""

    raw: str
    type: str
    x: float
    y: float
    z: float

    @classmethod
    def parse(cls, raw: str) -> "ObjectId":
        parts = raw.split("|")
        if len(parts) < 4:
            raise ValueError(f"object id {raw!r} is not Type|x|y|z")
        try:
            x, y, z = (float(p) for p in parts[1:4])
        except ValueError:
            raise ValueError(f"object id {raw!r} has a non-numeric position") from None
        return cls(raw, parts[0], x, y, z)


@dataclass(frozen=True)
class LowAction:
    action: str  # the api action: MoveAhead, RotateLeft, LookDown, PickupObject, ...
    high_idx: int


@dataclass(frozen=True)
class Annotation:
    high_descs: list[str]
    task_desc: str


@dataclass
class Trajectory:
    split: str
    task: str
    trial: str
    path: Path
    floor_plan: str
    init: tuple[float, float, int]  # x, z, rotation in degrees
    low_actions: list[LowAction]
    high_pddl: list[dict]
    annotations: list[Annotation]
    object_poses: list[tuple[str, float, float, float]] = field(default_factory=list)  # type, x, y, z

    @property
    def key(self) -> str:
        return f"{self.split}/{self.task}/{self.trial}"


def _get(data: dict, dotted: str, kind: type | tuple[type, ...], file: Path):
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise AlfredDataError(f"{file}: field '{dotted}' is missing")
        node = node[part]
    if not isinstance(node, kind):
        raise AlfredDataError(f"{file}: field '{dotted}' should be {getattr(kind, '__name__', kind)}, "
                              f"got {type(node).__name__}")
    return node


def load_trajectory(path: str | Path, split: str | None = None) -> Trajectory:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise AlfredDataError(f"{path}: cannot read ({err})") from None
    if not isinstance(data, dict):
        raise AlfredDataError(f"{path}: the top level must be an object")
    scene = _get(data, "scene", dict, path)
    init = _get(data, "scene.init_action", dict, path)
    for key in ("x", "z", "rotation"):
        _get(data, f"scene.init_action.{key}", (int, float), path)
    low = []
    for i, item in enumerate(_get(data, "plan.low_actions", list, path)):
        try:
            low.append(LowAction(str(item["api_action"]["action"]), int(item["high_idx"])))
        except (KeyError, TypeError, ValueError):
            raise AlfredDataError(f"{path}: field 'plan.low_actions[{i}]' needs api_action.action and high_idx") from None
    high = _get(data, "plan.high_pddl", list, path)
    anns = []
    for i, ann in enumerate(_get(data, "turk_annotations.anns", list, path)):
        if not isinstance(ann, dict) or not isinstance(ann.get("high_descs"), list):
            raise AlfredDataError(f"{path}: field 'turk_annotations.anns[{i}].high_descs' is missing")
        anns.append(Annotation([str(d) for d in ann["high_descs"]], str(ann.get("task_desc", ""))))
    poses = []
    for i, obj in enumerate(scene.get("object_poses", []) or []):
        try:
            pos = obj["position"]
            poses.append((str(obj["objectName"]).split("_")[0], float(pos["x"]), float(pos["y"]), float(pos["z"])))
        except (KeyError, TypeError, ValueError):
            raise AlfredDataError(f"{path}: field 'scene.object_poses[{i}]' needs objectName and position") from None
    return Trajectory(
        split=split or path.parents[2].name, task=path.parents[1].name, trial=path.parent.name, path=path,
        floor_plan=str(_get(data, "scene.floor_plan", str, path)),
        init=(float(init["x"]), float(init["z"]), int(round(float(init["rotation"])))),
        low_actions=low, high_pddl=high, annotations=anns, object_poses=poses,
    )


def trajectory_files(split: str, root: str | Path | None = None) -> list[Path]:
    if split not in SPLITS:
        raise AlfredDataError(f"unknown split {split!r}; one of {', '.join(SPLITS)}")
    return sorted((resolve_root(root) / "json_2.1.0" / split).glob("*/*/traj_data.json"))


def floor_plan_of(path: str | Path) -> str:
    """The floor plan of a trajectory file from its task folder's name (``...-Cabinet-424`` ->
    ``FloorPlan424``), without reading the file."""
    return "FloorPlan" + Path(path).parent.parent.name.rsplit("-", 1)[-1]


def iter_trajectories(split: str, root: str | Path | None = None, limit: int | None = None,
                      files: list[Path] | None = None) -> Iterator[Trajectory | AlfredDataError]:
    """Every trajectory of a split (sorted by folder, or in the order of ``files``); a bad file
    yields its error and the iteration goes on."""
    for k, path in enumerate(files if files is not None else trajectory_files(split, root)):
        if limit is not None and k >= limit:
            return
        try:
            yield load_trajectory(path, split)
        except AlfredDataError as err:
            yield err


@dataclass
class FloorPlan:
    name: str
    reachable: np.ndarray  # (N, 2) x, z on the 0.25 m grid
    object_types: list[str]
    openable: dict[str, list[float]]  # object id -> interaction pose [x, z, rotation, horizon]

    def object_ids(self) -> list[ObjectId]:
        out = []
        for raw in self.openable:
            try:
                out.append(ObjectId.parse(raw))
            except ValueError:
                continue
        return out


def load_floor_plan(name: str, root: str | Path | None = None) -> FloorPlan:
    base = resolve_root(root) / "layouts"
    layout = base / f"{name}-layout.npy"
    if not layout.is_file():
        raise AlfredDataError(f"{layout}: no layout for floor plan {name!r}")
    reachable = np.load(layout)
    if reachable.ndim != 2 or reachable.shape[1] != 2:
        raise AlfredDataError(f"{layout}: expected an (N, 2) array of x, z, got {reachable.shape}")

    def read_json(path: Path, default):
        if not path.is_file():
            return default
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise AlfredDataError(f"{path}: not valid JSON ({err.msg})") from None

    return FloorPlan(name, reachable.astype(float), list(read_json(base / f"{name}-objects.json", [])),
                     dict(read_json(base / f"{name}-openable.json", {})))
