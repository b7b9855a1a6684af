"""Recorded egocentric episodes (docs/formats.md), format 1.

One folder per episode::

    episode.json        format, id, scene, camera (+ intrinsics), instruction, target, categories,
                        instance_labels, actions, poses (one per frame), depth_scale
    rgb/NNNNNN.png      8-bit RGB
    depth/NNNNNN.png    uint16 millimetres (0 = no return)
    seg/NNNNNN.png      uint16 instance ids; their labels are ``instance_labels`` in episode.json
    true_map.npz        the replica's top-down truth on FILM's 5 cm map: ``obstacle`` and one
                        ``class/<Type>`` layer per object class (for map IoU; not needed to replay)

Frame k is what the camera saw at ``poses[k]``, before ``actions[k]``; the last action is Stop.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from film_pip.world import WorldDataError

FORMAT = 1
DEPTH_SCALE = 0.001  # metres per depth unit


class RecordingError(WorldDataError):
    """A recording that cannot be replayed; the message names the file and the field."""


@dataclass
class Frame:
    index: int
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) uint16 raw units (see depth_scale)
    seg: np.ndarray  # (H, W) uint16 instance ids
    pose: dict  # {"x", "z", "rotation"}


def write_frame(folder: Path, k: int, rgb: np.ndarray, depth_m: np.ndarray, seg: np.ndarray) -> None:
    for sub in ("rgb", "depth", "seg"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    mm = np.where(np.isfinite(depth_m), np.round(depth_m / DEPTH_SCALE), 0)
    cv2.imwrite(str(folder / "rgb" / f"{k:06d}.png"), rgb[..., ::-1])
    cv2.imwrite(str(folder / "depth" / f"{k:06d}.png"), np.clip(mm, 0, 65535).astype(np.uint16))
    cv2.imwrite(str(folder / "seg" / f"{k:06d}.png"), seg.astype(np.uint16))


def write_meta(folder: Path, meta: dict, obstacle: np.ndarray, classes: dict[str, np.ndarray]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    meta = {"format": FORMAT, "depth_scale": DEPTH_SCALE, **meta}
    (folder / "episode.json").write_text(json.dumps(meta, indent=1))
    np.savez_compressed(folder / "true_map.npz", obstacle=obstacle,
                        **{f"class/{k}": v for k, v in sorted(classes.items())})
    return folder


class Recording:
    """A recorded episode folder, read lazily frame by frame."""

    REQUIRED = ("id", "scene", "camera", "instruction", "target", "categories", "instance_labels", "actions",
                "poses")
    TYPES = {"id": str, "scene": dict, "camera": dict, "instruction": str, "target": dict, "categories": list,
             "instance_labels": dict, "actions": list, "poses": list}

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        path = self.folder / "episode.json"
        try:
            meta = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise RecordingError(f"{self.folder}: no episode.json (not a recording folder)") from None
        except UnicodeDecodeError as err:
            raise RecordingError(f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset "
                                 f"{err.start})") from None
        except json.JSONDecodeError as err:
            raise RecordingError(f"{path}: not JSON ({err.msg}, line {err.lineno})") from None
        if not isinstance(meta, dict):
            raise RecordingError(f"{path}: expected a JSON object, got {type(meta).__name__}")
        if meta.get("format") != FORMAT:
            raise RecordingError(f"{path}: field 'format' is {meta.get('format')!r}; this film-pip reads {FORMAT}")
        for key in self.REQUIRED:
            if key not in meta:
                raise RecordingError(f"{path}: field {key!r} is missing")
        for key, kind in self.TYPES.items():
            if not isinstance(meta[key], kind):
                raise RecordingError(f"{path}: field {key!r} must be a {kind.__name__}, got {type(meta[key]).__name__}")
        if not isinstance(meta["target"].get("type"), str):
            raise RecordingError(f"{path}: field 'target.type' must name the target's class")
        if not all(isinstance(p, dict) and all(isinstance(p.get(k), (int, float)) and not isinstance(p.get(k), bool)
                                               for k in ("x", "z", "rotation")) for p in meta["poses"]):
            raise RecordingError(f"{path}: field 'poses' must hold one {{x, z, rotation}} per frame")
        if not all(isinstance(a, str) for a in meta["actions"]) or not all(isinstance(c, str) for c in meta["categories"]):
            raise RecordingError(f"{path}: fields 'actions' and 'categories' must hold names")
        if len(meta["poses"]) != len(meta["actions"]):
            raise RecordingError(f"{path}: fields 'poses' ({len(meta['poses'])}) and 'actions' "
                                 f"({len(meta['actions'])}) must have one entry per frame")
        labels = meta["instance_labels"]
        if not isinstance(labels, dict) or not all(isinstance(v, str) and str(k).isdigit() for k, v in labels.items()):
            raise RecordingError(f"{path}: field 'instance_labels' must map instance ids to class names, "
                                 f"got {type(labels).__name__} {str(labels)[:60]}")
        self.meta = meta
        self.instance_labels = {int(k): v for k, v in labels.items()}

    @property
    def id(self) -> str:
        return self.meta["id"]

    def __len__(self) -> int:
        return len(self.meta["actions"])

    def _read(self, sub: str, k: int, flags: int, dtype) -> np.ndarray:
        path = self.folder / sub / f"{k:06d}.png"
        img = cv2.imread(str(path), flags)
        if img is None:
            raise RecordingError(f"{path}: missing or unreadable")
        if img.dtype != dtype:
            raise RecordingError(f"{path}: expected {np.dtype(dtype).name} pixels, got {img.dtype}")
        return img

    def frame(self, k: int) -> Frame:
        rgb = self._read("rgb", k, cv2.IMREAD_COLOR, np.uint8)[..., ::-1].copy()
        depth = self._read("depth", k, cv2.IMREAD_UNCHANGED, np.uint16)
        seg = self._read("seg", k, cv2.IMREAD_UNCHANGED, np.uint16)
        return Frame(k, rgb, depth, seg, self.meta["poses"][k])

    def frames(self) -> Iterator[Frame]:
        for k in range(len(self)):
            yield self.frame(k)

    def true_map(self) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
        path = self.folder / "true_map.npz"
        if not path.is_file():
            return None
        try:
            with np.load(path) as data:
                classes = {k.split("/", 1)[1]: data[k] for k in data.files if k.startswith("class/")}
                return data["obstacle"], classes
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            raise RecordingError(f"{path}: unreadable ({type(err).__name__}: {err})") from None



def find_recordings(root: str | Path) -> list[Path]:
    """Episode folders under ``root`` (itself, or its sub-folders holding an episode.json), sorted."""
    root = Path(root)
    if (root / "episode.json").is_file():
        return [root]
    found = sorted(p.parent for p in root.glob("*/episode.json"))
    if not found:
        raise RecordingError(f"{root}: no recorded episodes (folders with an episode.json)")
    return found
