"""A training run's folder: refusing to train over an earlier run, the checkpoints (the newest two kept, the
``latest`` pointer swapped atomically) and the log trimmed after a resume."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Callable, TypeVar

import torch
from diffusers.training_utils import EMAModel
from safetensors.torch import load_file, save_file

T = TypeVar("T")


def _state_tensors(modules: list[torch.nn.Module]) -> dict[str, torch.Tensor]:
    return {f"{k}.{name}": v.contiguous() for k, m in enumerate(modules) for name, v in m.state_dict().items()}


def _load_state_tensors(modules: list[torch.nn.Module], tensors: dict[str, torch.Tensor]) -> None:
    for k, m in enumerate(modules):
        m.load_state_dict({name.split(".", 1)[1]: v for name, v in tensors.items() if name.startswith(f"{k}.")})


class RunFolderError(ValueError):
    """``train.output_dir`` cannot be trained into as asked: it holds a run and ``--resume`` was not given,
    or no checkpoint of it can be read."""


def refuse_to_overwrite(out: Path, resume: bool, overwrite: bool = False, log: Callable = print) -> None:
    """A run folder with checkpoints or exported weights is never trained over from step 0, unless
    ``overwrite`` (``--overwrite``) says to delete that run first."""
    if resume:
        return
    held = sorted(p.name for p in out.glob("checkpoint-*")) + (["final"] if (out / "final").is_dir() else [])
    if held and overwrite:
        log(f"--overwrite: deleting the run in {out} ({', '.join(held)}, its log)")
        for name in held:
            shutil.rmtree(out / name, ignore_errors=True)
        for name in ("latest", "log.jsonl"):
            (out / name).unlink(missing_ok=True)
    elif held:
        raise RunFolderError(f"train.output_dir={out} already holds a run ({', '.join(held)}): pass --resume to "
                             "continue it, --overwrite to delete it, or set another train.output_dir")


def open_run_folder(out: Path, config_text: str, resume: bool, overwrite: bool, log: Callable = print) -> Path:
    """A run folder to train into: refused over an earlier run (``refuse_to_overwrite``), made, and given the
    run's ``config.yaml``."""
    refuse_to_overwrite(out, resume, overwrite, log)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(config_text)
    return out


def cached(path: Path, key: str, build: Callable[[], T], save: Callable[[T, Path], None],
           load: Callable[[Path], T]) -> tuple[T, bool]:
    """``path``'s contents if ``<stem>.key.json`` beside it holds ``key``; else ``build()``, saved there
    (with its key after it, so a kill mid-save leaves no valid cache). (value, whether it was built)."""
    key_file = path.with_suffix(".key.json")
    if path.is_file() and key_file.is_file() and key_file.read_text() == key:
        return load(path), False
    value = build()
    save(value, path)
    key_file.write_text(key)
    return value, True


def trim_log(path: Path, step: int) -> None:
    """After a resume at ``step``: drop the log records of the steps after it, which the resumed run logs
    again (a kill between two checkpoints would otherwise leave them twice)."""
    if not path.is_file():
        return
    kept = []
    for line in path.read_text().splitlines(keepends=True):
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by the kill
        if not line.endswith("\n"):
            continue
        at = row.get("step", row.get("eval", {}).get("step") if isinstance(row.get("eval"), dict) else None)
        if at is None or at <= step:
            kept.append(line)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(kept))
    os.replace(tmp, path)


class Checkpointer:
    keep = 2

    def __init__(self, root: Path):
        self.root = root

    def latest(self) -> Path | None:
        pointer = self.root / "latest"
        if not pointer.is_file():
            return None
        path = self.root / pointer.read_text().strip()
        return path if path.is_dir() else None

    def save(self, step: int, modules, optimizer, lr_scheduler, ema: EMAModel, extra: dict) -> None:
        def write(folder: Path) -> None:
            save_file(_state_tensors(modules), str(folder / "model.safetensors"))
            torch.save({"optimizer": optimizer.state_dict(), "lr_scheduler": lr_scheduler.state_dict(),
                        "ema": ema.state_dict()}, folder / "trainer_state.pt")

        self.save_with(step, write, extra)

    def save_with(self, step: int, write: Callable[[Path], None], extra: dict) -> None:
        """``checkpoint-<step>``: ``write(folder)`` fills a side folder, which is renamed into place; then
        ``latest`` points at it and only the newest ``keep`` stay."""
        final = self.root / f"checkpoint-{step}"
        tmp = self.root / f".checkpoint-{step}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        write(tmp)
        (tmp / "state.json").write_text(json.dumps({"step": step, **extra}))
        shutil.rmtree(final, ignore_errors=True)
        os.replace(tmp, final)
        pointer_tmp = self.root / ".latest.tmp"
        pointer_tmp.write_text(final.name)
        os.replace(pointer_tmp, self.root / "latest")
        for old in self.saved()[:-self.keep]:  # the one before stays, in case the newest is ever corrupted
            shutil.rmtree(old, ignore_errors=True)

    def saved(self) -> list[Path]:
        """The checkpoint folders, oldest first."""
        found = [p for p in self.root.glob("checkpoint-*") if p.is_dir() and p.name.split("-")[-1].isdigit()]
        return sorted(found, key=lambda p: int(p.name.split("-")[-1]))

    def load(self, path: Path, modules, optimizer, lr_scheduler, ema: EMAModel) -> dict:
        _load_state_tensors(modules, load_file(str(path / "model.safetensors")))
        state = torch.load(path / "trainer_state.pt", weights_only=True)
        optimizer.load_state_dict(state["optimizer"])
        lr_scheduler.load_state_dict(state["lr_scheduler"])
        ema.load_state_dict(state["ema"])
        return json.loads((path / "state.json").read_text())


def resume_point(ckpt: Checkpointer, load: Callable[[Path], dict], log: Callable = print,
                 run_log: Path | None = None) -> tuple[int, float]:
    """``--resume``: (step, wall seconds) of the newest checkpoint that ``load(path)`` restores (it returns
    the checkpoint's ``state.json``); one that cannot be read is named and the one before it tried. The run
    log (``run_log``) is cut back to that step."""
    latest = ckpt.latest()
    if latest is None:
        log(f"--resume: no checkpoint in {ckpt.root} yet; starting at step 0")
        return 0, 0.0
    candidates = [latest] + [p for p in reversed(ckpt.saved()) if p != latest]
    for path in candidates:
        try:
            state = load(path)
        except Exception as err:  # noqa: BLE001 - any unreadable file: say which, try the one before
            log(f"{path}: cannot be read ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}); "
                "trying the checkpoint before it")
            continue
        log(f"resumed from {path} at step {state['step']}")
        if run_log is not None:
            trim_log(run_log, state["step"])
        return state["step"], state.get("wall_seconds", 0.0)
    raise RunFolderError(f"{ckpt.root}: no checkpoint can be read ({', '.join(p.name for p in candidates)}); "
                         "start in another train.output_dir")
