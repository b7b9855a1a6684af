"""Shared fixtures: tiny models and small episode sets, all on CPU, all seeded.

ALFRED: the tests read the full data from the project's data root (``FILM_PIP_ALFRED_ROOT``, else
``shared/alfred`` next to the checkout's folder). Where it is absent they read the slice shipped in
``tests/data/alfred`` instead, and the few tests that need the whole dataset skip, saying how to get it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from adapters.alfred.data import default_root

ALFRED_SLICE = Path(__file__).resolve().parent / "data" / "alfred"
FULL_ALFRED = (default_root() / "json_2.1.0").is_dir()
if not FULL_ALFRED:
    os.environ["FILM_PIP_ALFRED_ROOT"] = str(ALFRED_SLICE)
needs_full_alfred = pytest.mark.skipif(
    not FULL_ALFRED, reason="needs the full ALFRED json_2.1.0 (README, 'ALFRED data'): set FILM_PIP_ALFRED_ROOT "
    "or put it in shared/alfred next to the checkout's folder; the shipped slice has 17 trajectories")

from film_pip.config import PIPModelSection

TINY_MODEL = dict(
    block_out_channels=[8, 16],
    down_block_types=["CrossAttnDownBlock2D", "DownBlock2D"],
    up_block_types=["UpBlock2D", "CrossAttnUpBlock2D"],
    layers_per_block=1,
    attention_head_dim=2,
    norm_num_groups=8,
    prediction_type="sample",
)


@pytest.fixture(autouse=True)
def _seed():
    torch.manual_seed(0)
    np.random.seed(0)


@pytest.fixture(scope="session")
def tiny_model_cfg() -> PIPModelSection:
    return PIPModelSection(**TINY_MODEL)


@pytest.fixture(scope="session")
def onehot_encoder():
    from film_pip.text_encoders.onehot import OneHotEncoder

    return OneHotEncoder()


@pytest.fixture(scope="session")
def minilm_encoder():
    from film_pip.text_encoders.minilm import MiniLMEncoder

    return MiniLMEncoder()


def tiny_config_dict(tmp_path, setting: str = "mo1g", encoder: str = "onehot", **train) -> dict:
    return {
        "world": {"type": "compile", "setting": setting, "size": [8, 8], "max_steps": 24},
        "planner": {"type": "pip", "checkpoint": str(tmp_path / "run" / "final"), "num_inference_steps": 2},
        "text_encoder": {"type": encoder},
        "model": dict(TINY_MODEL),
        "data": {"episodes": 40, "seed": 3, "phrasings": "train"},
        "train": {"output_dir": str(tmp_path / "run"), "max_steps": 4, "batch_size": 8,
                  "checkpoint_every": 2, "warmup_steps": 1, "log_every": 1, **train},
        "eval": {"batch_size": 8},
    }
