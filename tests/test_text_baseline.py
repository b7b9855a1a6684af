"""Table 2's text row (issue 33): an offline-RL baseline told the instruction as the sentence embedding of
the frozen text encoder that PIP uses, instead of the named objects' ids."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from adapters.compile.evaluate import evaluate
from adapters.compile.task import CompileTask
from adapters.compile.world import CompileWorld, CompileWorldConfig
from film_pip.config import OnTheFlyConfig
from film_pip.offline_dataset import load_dataset
from film_pip.planners import build_planner
from film_pip.planners.base import CheckpointMismatchError
from film_pip.planners.grid_encoder import GridIdEncoderFactory, GridObservation, grid_observation
from film_pip.training import train
from tests.test_offline_baselines import _cfg


def _request(seed: int = 5):
    world = CompileWorld(CompileWorldConfig(setting="mo1g"))
    return world, CompileTask(world.generate(1, seed, "canonical")[0]).plan_request()


def test_the_observation_is_the_labels_and_the_words_only(minilm_encoder):
    world, request = _request()
    grid, text = GridObservation(world.vocabulary(), minilm_encoder)(request)
    np.testing.assert_array_equal(grid, grid_observation(request, world.vocabulary())[:1])
    assert grid.dtype == np.uint8 and text.dtype == np.float32 and text.shape == (minilm_encoder.label_dim,)
    hidden, mask = minilm_encoder.embed_text([request.instruction])  # PIP's token states, mean-pooled
    pooled = (hidden[0][mask[0]]).mean(0)
    np.testing.assert_allclose(text, torch.nn.functional.normalize(pooled, dim=0).numpy(), atol=1e-5)
    observe = GridObservation(world.vocabulary(), minilm_encoder)
    # other words, other input; other ids behind the same words, the same input (it reads no ids)
    reworded = dataclasses.replace(request, instruction=request.instruction + " then wait")
    assert not np.allclose(observe(reworded)[1], text)
    hints = dict(request.goal_hints, target=next(n for n in world.vocabulary() if n != request.goal_hints["target"]))
    renamed = dataclasses.replace(request, goal_hints=hints)
    np.testing.assert_array_equal(observe(renamed)[1], text)
    assert not np.array_equal(grid_observation(renamed, world.vocabulary()), grid_observation(request, world.vocabulary()))


def test_the_strong_encoder_reads_the_words(minilm_encoder):
    world, request = _request()
    vocab = world.vocabulary()
    observe = GridObservation(vocab, minilm_encoder)
    enc = GridIdEncoderFactory(vocabulary_size=len(vocab), embed_dim=8, conv_channels=[8, 8], fc=[16],
                               target_match=True, neighbour_scores=True, agent_id=vocab.index("agent") + 1,
                               text_dim=observe.text_dim).create([(1, *request.shape), (observe.text_dim,)])
    torch.manual_seed(0)
    a = observe.batch([request])
    b = observe.batch([dataclasses.replace(request, instruction="go to the far corner of the room")])
    out_a = enc([torch.from_numpy(x) for x in a])
    out_b = enc([torch.from_numpy(x) for x in b])
    assert out_a.shape == (1, 16) and not torch.allclose(out_a, out_b)


@pytest.mark.parametrize("kind", ["bc", "iql", "dt"])  # a discrete policy, an actor-critic, a transformer
def test_the_text_row_trains_and_plans_through_the_slot(tmp_path, kind):
    cfg = _cfg(tmp_path, kind, **{"planner.instruction": "text", "train.max_steps": 20, "train.eval_every": 10})
    final = train(cfg, progress=False, log=lambda _: None)
    meta = json.loads((final / "planner_config.json").read_text())
    assert meta["text_encoder"]["type"] == "minilm" and meta["text_dim"] == 384
    shape = load_dataset(tmp_path / kind / "dataset.h5").dataset_info.observation_signature.shape
    assert [tuple(s) for s in shape] == [(1, 16, 16), (384,)]
    log = [json.loads(line) for line in (tmp_path / kind / "log.jsonl").read_text().splitlines()]
    assert [r["eval"]["step"] for r in log if "eval" in r] == [10, 20]
    planner = build_planner({"type": kind, "checkpoint": str(final), "size": "paper", "instruction": "text"})
    world = CompileWorld(cfg.world)
    episodes = world.generate(4, 77, "heldout")
    summary = evaluate(planner, episodes, OnTheFlyConfig(replan_every=1, retries=0), batch_size=4,
                       progress=False, make_task=world.make_task)
    assert summary["episodes"] == 4
    request = CompileTask(episodes[0]).plan_request()
    again = build_planner({"type": kind, "checkpoint": str(final), "size": "paper", "instruction": "text"})
    assert again.plan(request).actions == planner.plan(request).actions and len(planner.plan(request).actions) == 1


def test_a_checkpoint_and_a_config_that_disagree_on_the_instruction_fail_in_one_line(tmp_path):
    with pytest.raises(CheckpointMismatchError, match="reads the instruction as ids; planner.instruction=text"):
        build_planner({"type": "bc", "checkpoint": "builtin:bc-mo1g", "instruction": "text"})
    build_planner({"type": "bc", "checkpoint": "builtin:bc-mo1g"})  # the ids it was trained on
