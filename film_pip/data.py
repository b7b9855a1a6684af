"""Training data for PIP: label ids plus a vocabulary, never pre-embedded canvases.

A 20k-sample 16 x 16 set is a few MB as int16 ids; embedded at 384 floats a cell it would be
gigabytes. The pipeline gathers embeddings from its frozen label table at the point of use.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file, save_file


@dataclass
class PlanDataset:
    labels: np.ndarray           # (N, H, W) int16 ids into ``vocabulary``
    vocabulary: list[str]
    instruction_ids: np.ndarray  # (N,) int32 ids into ``instructions``
    instructions: list[str]
    path: np.ndarray             # (N, H, W) uint8, 1 on the expert's remaining path
    goal: np.ndarray             # (N, H, W) float16 in [0, 1]: one-hot target or belief blob
    # per distinct instruction, where the world knows them: [start, end, role] character spans of the
    # words whose role in the plan is known (Kuka: 1 on the top cube's colour word, 0 on the bottom's)
    instruction_roles: list[list[list[float]]] | None = None
    # per distinct instruction, where the world has one: the same constraints in the world's canonical
    # phrasing (Kuka: "Stack X cube on top of Y cube." per sentence), for ``train.phrasing_reader_steps``
    instruction_canonical: list[str | None] | None = None

    def __len__(self) -> int:
        return int(self.labels.shape[0])

    @property
    def size(self) -> tuple[int, int]:
        return int(self.labels.shape[1]), int(self.labels.shape[2])

    def save(self, path: str | Path) -> None:
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        save_file({"labels": self.labels, "instruction_ids": self.instruction_ids,
                   "path": self.path, "goal": self.goal}, str(path / "arrays.safetensors"))
        (path / "strings.json").write_text(json.dumps(
            {"vocabulary": self.vocabulary, "instructions": self.instructions,
             "instruction_roles": self.instruction_roles,
             "instruction_canonical": self.instruction_canonical}))

    @classmethod
    def load(cls, path: str | Path) -> "PlanDataset":
        path = Path(path)
        arrays = load_file(str(path / "arrays.safetensors"))
        strings = json.loads((path / "strings.json").read_text())
        return cls(arrays["labels"], strings["vocabulary"], arrays["instruction_ids"],
                   strings["instructions"], arrays["path"], arrays["goal"], strings.get("instruction_roles"),
                   strings.get("instruction_canonical"))


class DatasetBuilder:
    """Collects samples, interning label names and instruction strings as ids."""

    def __init__(self, vocabulary: list[str]):
        self.vocabulary = list(vocabulary)
        self._vocab = {n: i for i, n in enumerate(self.vocabulary)}
        self._instr: dict[str, int] = {}
        self._roles: dict[str, list] = {}
        self._canonical: dict[str, str] = {}
        self.rows: list[tuple[np.ndarray, int, np.ndarray, np.ndarray]] = []

    def add(self, label_grid: np.ndarray, names: list[str], instruction: str,
            path: np.ndarray, goal: np.ndarray, roles: list | None = None, canonical: str | None = None) -> None:
        remap = np.array([self._intern(n) for n in names], dtype=np.int16)
        iid = self._instr.setdefault(instruction, len(self._instr))
        if roles is not None:
            self._roles.setdefault(instruction, [list(r) for r in roles])
        if canonical is not None:
            self._canonical.setdefault(instruction, canonical)
        self.rows.append((remap[label_grid], iid, path.astype(np.uint8), goal.astype(np.float16)))

    def _intern(self, name: str) -> int:
        if name not in self._vocab:
            self._vocab[name] = len(self.vocabulary)
            self.vocabulary.append(name)
        return self._vocab[name]

    def build(self) -> PlanDataset:
        labels, iids, paths, goals = zip(*self.rows)
        roles = [self._roles.get(t, []) for t in self._instr] if self._roles else None
        canonical = [self._canonical.get(t) for t in self._instr] if self._canonical else None
        return PlanDataset(np.stack(labels), self.vocabulary, np.asarray(iids, dtype=np.int32),
                           list(self._instr), np.stack(paths), np.stack(goals), roles, canonical)
