"""The phrasing reader: any phrasing rewritten into the world's canonical phrasing, which the encoder reads."""

import json

import pytest
import torch

from adapters.kuka.instructions import canonical_text, planner_text


def _pipe(minilm_encoder, tiny_model_cfg, **model):
    from film_pip.models.pipeline_pip import PIPPipeline

    cfg = tiny_model_cfg.model_copy(update={"phrasing_reader_layers": 1, "phrasing_reader_width": 32, **model})
    return PIPPipeline.create(cfg, minilm_encoder, ["red cube", "blue cube"], (8, 8))


def test_untrained_reader_refuses_and_each_sentence_is_written_alone(minilm_encoder, tiny_model_cfg):
    pipe = _pipe(minilm_encoder, tiny_model_cfg)
    with pytest.raises(ValueError, match="not been trained"):
        pipe.encode_instructions(["Put red on blue."])
    words = minilm_encoder.word_pieces(["stack red blue cube"])[0]
    pipe.phrasing_reader.set_geometry(9, words)
    reader = pipe.phrasing_reader
    logits = reader(*pipe.embed_instructions(["Put red on blue.", "Then green onto yellow, please."]))
    assert logits.shape == (2, 9, len(words))
    both, first, second = pipe.read_phrasings(["Put red on blue. Then green onto yellow, please.",
                                               "Put red on blue.", "Then green onto yellow, please."])
    assert both == f"{first} {second}" and set(minilm_encoder.word_pieces([both])[0]) <= set(words)
    assert pipe.read_phrasings([""]) == [""]  # the unconditional instruction stays empty
    assert len(minilm_encoder.word_pieces([first])[0]) == 9
    tokens, mask = pipe.encode_instructions(["Put red on blue. Then green onto yellow, please."])
    assert torch.equal(tokens, pipe.embed_instructions([both])[0])
    with pytest.raises(ValueError, match="do not fit"):
        pipe.phrasing_reader.set_geometry(40, words)


def test_the_unet_trains_on_the_canonical_phrasing_without_a_reader_pass(minilm_encoder, tiny_model_cfg):
    """Behind a phrasing reader the UNet's training reads each state's canonical phrasing (teacher-forced):
    an untrained reader, which refuses to write, is never asked, and no phrasing as said is encoded."""
    import numpy as np

    from film_pip.data import PlanDataset
    from film_pip.training import diffusion_loss

    pipe = _pipe(minilm_encoder, tiny_model_cfg)
    said = ["Put red on blue.", "Blue goes under red, please."]
    canon = ["Stack red cube on top of blue cube.", "Stack red cube on top of blue cube."]
    n = 4
    ds = PlanDataset(labels=np.zeros((n, 8, 8), np.int16), vocabulary=["red cube", "blue cube"],
                     instruction_ids=np.array([0, 1, 0, 1], np.int32), instructions=said,
                     path=np.zeros((n, 8, 8), np.uint8), goal=np.zeros((n, 8, 8), np.float16),
                     instruction_canonical=canon)
    loss = diffusion_loss(pipe, ds, torch.arange(n), torch.Generator().manual_seed(0), 4.0, torch.device("cpu"))
    assert torch.isfinite(loss)
    assert canon[0] in pipe._instructions and not set(said) & set(pipe._instructions)
    with pytest.raises(ValueError, match="not been trained"):  # the said phrasings would need the reader
        diffusion_loss(pipe, PlanDataset(**{**ds.__dict__, "instruction_canonical": None}), torch.arange(n),
                       torch.Generator().manual_seed(0), 4.0, torch.device("cpu"))
    with pytest.raises(ValueError, match="not been trained"):  # a state without one reads the reader's writing
        diffusion_loss(pipe, PlanDataset(**{**ds.__dict__, "instruction_canonical": [canon[0], None]}),
                       torch.arange(n), torch.Generator().manual_seed(0), 4.0, torch.device("cpu"))


def test_written_word_pieces_read_back_as_the_canonical_states(minilm_encoder):
    """What the reader writes is read by the encoder as the canonical phrasing itself: the round trip
    through the written text gives the canonical phrasing's states exactly."""
    text = canonical_text([("red", "blue"), ("green", "red")])
    pieces = minilm_encoder.word_pieces([text])[0]
    assert len(pieces) == 18
    back = minilm_encoder.text_of(pieces)
    assert back.lower() == text.lower()
    a, _ = minilm_encoder.embed_text([text])
    b, _ = minilm_encoder.embed_text([back])
    assert torch.equal(a, b)


def test_canonical_phrasings_of_unequal_sentences_are_refused(minilm_encoder, tiny_model_cfg):
    from film_pip.data import PlanDataset
    from film_pip.phrasing_distillation import distill_phrasing_reader

    pipe = _pipe(minilm_encoder, tiny_model_cfg)
    ds = PlanDataset(labels=None, vocabulary=[], instruction_ids=None, path=None, goal=None,
                     instructions=["red on blue.", "green on red.", "a. b."],
                     instruction_canonical=["Stack red cube on top of blue cube.", "Stack green on red.",
                                            "Stack red cube on top of blue cube. Stack red cube on top of blue cube."])
    from film_pip.phrasing_distillation import sentence_pairs

    assert sentence_pairs(["a. b.", "c.", "d. e."], ["A. B.", None, "D."], log=lambda _: None) == [("a.", "A."),
                                                                                                   ("b.", "B.")]
    with pytest.raises(ValueError, match="must all have the same length"):
        distill_phrasing_reader(pipe, ds, 1, 2, 1e-3, 0, log=lambda _: None, progress=False)
    ds.instruction_canonical = None
    with pytest.raises(ValueError, match="no canonical phrasing"):
        distill_phrasing_reader(pipe, ds, 1, 2, 1e-3, 0, log=lambda _: None, progress=False)


def test_kuka_states_carry_the_canonical_phrasing_of_their_visible_constraints():
    from adapters.kuka.world import KukaWorld
    from film_pip.config import DataConfig

    world = KukaWorld()
    data = world.training_set(DataConfig(episodes=6, seed=2, instruction_grammar=1.0), log=lambda _: None)
    assert len(data.instruction_canonical) == len(data.instructions)
    for text, canon in zip(data.instructions, data.instruction_canonical):
        assert canon.count("Stack ") == text.count(". ") + text.count("? ") + text.count("! ") + 1
        assert canon.startswith("Stack ") and text != canon
    assert canonical_text([("red", "blue"), ("green", "yellow")]) == planner_text(
        ["Stack red cube on top of blue cube.", "Stack green cube on top of yellow cube."], [], "language")


def test_tiny_reader_distils_the_grammar_and_reloads(tmp_path):
    """A tiny planner with a one-layer phrasing reader, trained on grammar sentences: it writes the held-out
    instructions' canonical phrasings better than chance, and the checkpoint reloads to the same writing."""
    from film_pip.config import load_config
    from film_pip.models.pipeline_pip import PIPPipeline
    from film_pip.training import train
    from tests.conftest import TINY_MODEL

    cfg = load_config(raw={
        "world": {"type": "kuka", "mode": "single", "train_modes": ["single"], "eval_instructions": ["dev"]},
        "planner": {"type": "pip"}, "text_encoder": {"type": "minilm"},
        "model": {**TINY_MODEL, "phrasing_reader_layers": 1, "phrasing_reader_width": 64, "token_center": True},
        "data": {"episodes": 200, "seed": 3, "instruction_grammar": 1.0},
        "train": {"output_dir": str(tmp_path / "run"), "max_steps": 1, "batch_size": 2, "warmup_steps": 1,
                  "eval_every": 1, "eval_episodes": 1, "phrasing_reader_steps": 300,
                  "phrasing_reader_learning_rate": 2e-3}})
    final = train(cfg, progress=False, log=lambda _: None)
    lines = [json.loads(line) for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    result = next(line["phrasing_reader"] for line in lines if "phrasing_reader" in line)
    assert (result["tokens_per_sentence"], result["vocabulary"]) == (9, 10)
    first, last = result["curve"][0], result["curve"][-1]
    assert last["held_out_sentences"] >= 5
    # 12 canonical sentences (ordered colour pairs): chance is 8 %
    assert last["written_right_pct"] > 30 and last["word_pieces_right_pct"] > first["word_pieces_right_pct"]
    assert any(line.get("eval", {}).get("after") == "phrasing_reader" for line in lines)
    pipe = PIPPipeline.from_pretrained(final)
    assert pipe.meta["training"]["phrasing_reader_steps"] == 300
    texts = ["Put the red cube under the blue cube.", "Put the blue cube under the red cube."]
    written = pipe.read_phrasings(texts)
    assert written == PIPPipeline.from_pretrained(final).read_phrasings(texts)
    assert all(len(minilm_pieces(pipe, w)) == 9 for w in written)


def minilm_pieces(pipe, text: str) -> list[int]:
    return pipe.text_encoder.word_pieces([text])[0]


def test_a_break_inside_one_constraint_sentence_stays_one_sentence():
    from adapters.kuka.instructions import finished

    assert finished("Take the red cube. Then put it on blue") == "Take the red cube, Then put it on blue."
    assert planner_text(["Take red!  Put it on blue.", "green on yellow"], [], "language") == (
        "Take red, Put it on blue. green on yellow.")


def test_shipped_language_planner_moves_the_cube_its_words_put_on_top():
    """The same words in the other order: "blue under red" puts red on blue, "red under blue" blue on red.
    The shipped planner writes the two canonical phrasings, its conditioning differs, and so do the cube
    it picks and the one it paints as goal."""
    from adapters.kuka.canvas import support_at
    from adapters.kuka.episodes import KukaEpisode, generate_episode
    from adapters.kuka.psi import read_plan
    from adapters.kuka.task import KukaTask
    from adapters.kuka.world import KukaWorld
    from film_pip.config import load_config
    from film_pip.planners import build_planner

    cfg = load_config("configs/kuka-stack.yaml")
    world, planner = KukaWorld(cfg.world), build_planner(cfg.planner)
    blocks = generate_episode("rearrange", "multi", 3, 31).blocks
    said = {(("red", "blue"), ("green", "yellow")): ["Put the blue cube under the red cube.",
                                                    "Could you get yellow beneath green?"],
            (("blue", "red"), ("yellow", "green")): ["Put the red cube under the blue cube.",
                                                    "Could you get green beneath yellow?"]}
    moves, tokens, written = [], [], []
    for constraints, sentences in said.items():
        task = KukaTask(KukaEpisode("swap", "rearrange", "single", blocks, list(constraints), sentences), world.scene,
                        cfg.world.expert_order)
        request = world.request(task)
        tokens.append(planner.pipeline.encode_instructions([request.instruction])[0])
        written.append(planner.pipeline.read_phrasings([request.instruction])[0])
        plan = planner.plan_batch([request])[0]
        top, place = read_plan(plan.path_map, plan.goal_map, task.blocks())
        moves.append((top, support_at(task.blocks(), top, place)))
    assert written == ["stack red cube on top of blue cube.", "stack blue cube on top of red cube."]
    assert (tokens[0] - tokens[1]).abs().mean() > 0.01
    assert moves == [("red", "blue"), ("blue", "red")]
