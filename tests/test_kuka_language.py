"""Kuka language: the training grammar never says an evaluation sentence, and word order reaches the plan."""

import json
import random

import torch

from adapters.kuka import grammar
from adapters.kuka.episodes import COLOURS, generate_episode
from adapters.kuka.phrasings import COMPLEX_BELOW, COMPLEX_ON_TOP, DEV_BELOW, DEV_ON_TOP, simple_instruction

PAIRS = [(t, b) for t in COLOURS for b in COLOURS if t != b]
HELD_OUT_TEMPLATES = COMPLEX_ON_TOP + COMPLEX_BELOW + DEV_ON_TOP + DEV_BELOW
EVALUATION = {grammar.normalise(tpl.format(top=t, bottom=b)) for tpl in HELD_OUT_TEMPLATES for t, b in PAIRS}


def test_grammar_never_produces_an_evaluation_sentence():
    """Exhaustive where it matters, sampled elsewhere. Without its filter the grammar does say some of the
    CI and dev sentences ("Move X onto Y."); every frame that could is listed whole, and none of its
    output normalises to an evaluation sentence. A large sample of real sentences is disjoint too."""
    risky = {tpl: grammar.frames_producing(tpl) for tpl in HELD_OUT_TEMPLATES}
    assert sum(map(bool, risky.values())) >= 5, "the check below would not bite"
    frames = list(dict.fromkeys(f for found in risky.values() for f in found))
    listed = {grammar.normalise(t.format(top=a, bottom=b)) for t in grammar.all_templates(frames) for a, b in PAIRS[:2]}
    assert len(listed) > 100_000 and not listed & EVALUATION
    rng = random.Random(0)
    drawn = {grammar.normalise(grammar.grammar_instruction(*rng.choice(PAIRS), rng)) for _ in range(100_000)}
    assert len(drawn) > 50_000 and not drawn & EVALUATION
    assert grammar.normalise("Move red onto blue!") in EVALUATION  # normalising ignores case and punctuation


def test_grammar_says_both_argument_orders_in_every_form():
    rng = random.Random(1)
    sentences = [grammar.grammar_instruction("red", "blue", rng) for _ in range(3000)]
    assert len(set(sentences)) > 2900
    red_first = [s for s in sentences if s.lower().index("red") < s.lower().index("blue")]
    assert 0.25 < len(red_first) / len(sentences) < 0.9  # "red on blue" and "blue under red" both common
    assert sum(s.endswith("?") for s in sentences) > 100  # questions
    assert any(s.lower().startswith(("please", "kindly")) for s in sentences)
    assert any(len(s.split()) <= 4 for s in sentences)  # terse forms ("Red on blue.")
    assert all(s[0].isupper() and s[-1] in ".?" for s in sentences)
    ep = generate_episode("stack", "multi", 0, 1, "grammar")
    assert all(t in s.lower() and b in s.lower() for (t, b), s in zip(ep.constraints, ep.instructions))


def test_training_states_mix_grammar_sentences_with_the_templates():
    from adapters.kuka.training import training_set
    from adapters.kuka.world import KukaWorld
    from film_pip.config import DataConfig

    def texts(share):
        data = training_set(KukaWorld(), DataConfig(episodes=40, seed=3, instruction_grammar=share),
                            log=lambda _: None, progress=False)
        return data, [data.instructions[i] for i in data.instruction_ids]

    base, plain = texts(0.0)
    mixed_data, mixed = texts(0.5)
    templates = {simple_instruction(t, b, v) for t, b in PAIRS for v in range(2)}
    assert (base.labels == mixed_data.labels).all() and (base.path == mixed_data.path).all()
    single = [t for t in mixed if t.count(".") + t.count("?") == 1]
    from_grammar = [t for t in single if t not in templates]
    assert 0.3 < len(from_grammar) / len(single) < 0.7
    assert all(t in templates for t in plain if t.count(".") == 1)


def test_swapped_roles_give_other_tokens_and_conditioning(minilm_encoder, tiny_model_cfg):
    """MiniLM's contextual states, then the text reader: "red under blue" is not "blue under red"."""
    from film_pip.models.pipeline_pip import PIPPipeline

    a, b = "Put the red cube under the blue cube.", "Put the blue cube under the red cube."
    tokens, mask = minilm_encoder.embed_text([a, b])
    assert mask[0].sum() == mask[1].sum()
    assert not torch.allclose(tokens[0].mean(0), tokens[1].mean(0), atol=1e-3)  # more than a permutation
    cfg = tiny_model_cfg.model_copy(update={"text_reader_layers": 1, "text_reader_width": 16, "text_film": True})
    pipe = PIPPipeline.create(cfg, minilm_encoder, ["red cube", "blue cube"], (8, 8))
    canvas = pipe.encode_canvas(torch.zeros(2, 8, 8, dtype=torch.long))
    tok, m = pipe.encode_instructions([a, b])
    _, cond = pipe.condition(canvas, tok, m)
    assert cond["encoder_hidden_states"].shape == (2, tok.shape[1], 16)
    assert not torch.allclose(cond["encoder_hidden_states"][0], cond["encoder_hidden_states"][1], atol=1e-4)
    assert not torch.allclose(cond["class_labels"][0], cond["class_labels"][1], atol=1e-4)


def test_tiny_planner_trains_on_grammar_sentences_and_reloads_its_reader(tmp_path):
    """Two steps of a tiny PIP with MiniLM and a one-layer text reader on grammar sentences; the
    checkpoint keeps the reader (diffusers-native) and reloads to the same conditioning."""
    from adapters.kuka.world import KukaWorld
    from film_pip.config import load_config
    from film_pip.models.pipeline_pip import PIPPipeline
    from film_pip.training import load_or_build_dataset, train
    from tests.conftest import TINY_MODEL

    cfg = load_config(raw={
        "world": {"type": "kuka", "eval_instructions": ["simple", "dev"]}, "planner": {"type": "pip"},
        "text_encoder": {"type": "minilm"},
        "model": {**TINY_MODEL, "text_reader_layers": 1, "text_reader_width": 16, "text_film": True,
                  "token_center": True},
        "data": {"episodes": 8, "seed": 3, "instruction_grammar": 1.0},
        "train": {"output_dir": str(tmp_path / "run"), "max_steps": 2, "batch_size": 4, "warmup_steps": 1,
                  "eval_every": 2, "eval_episodes": 1, "reader_pretrain_steps": 60}})
    final = train(cfg, progress=False, log=lambda _: None)
    data = load_or_build_dataset(cfg, KukaWorld(cfg.world), tmp_path / "run", log=lambda _: None)
    templates = {simple_instruction(t, b, v) for t, b in PAIRS for v in range(2)}
    assert not set(data.instructions) & templates and len(set(data.instructions)) == len(data.instructions)
    assert (final / "instruction_reader" / "diffusion_pytorch_model.safetensors").is_file()
    log = (tmp_path / "run" / "log.jsonl").read_text().splitlines()
    assert '"satisfied_dev"' in [line for line in log if '"eval"' in line][-1]
    pretrained = json.loads(next(line for line in log if "reader_pretrain" in line))["reader_pretrain"]
    assert pretrained["labelled_instructions"] == len(data.instructions)
    assert pretrained["classes"] == 8 and pretrained["role_accuracy_last_50_steps"] > 30  # chance: 12.5
    pipe = PIPPipeline.from_pretrained(final)
    assert pipe.instruction_reader is not None
    text = data.instructions[:2]
    canvas = pipe.encode_canvas(torch.zeros(2, 24, 24, dtype=torch.long))
    _, cond = pipe.condition(canvas, *pipe.encode_instructions(text))
    again = PIPPipeline.from_pretrained(final)
    _, cond2 = again.condition(canvas, *again.encode_instructions(text))
    assert torch.allclose(cond["encoder_hidden_states"], cond2["encoder_hidden_states"])


def test_role_labels_land_on_the_colour_tokens_of_their_own_sentence(minilm_encoder, tiny_model_cfg):
    """The reader's pretraining targets: each colour token's colour and role (2 x colour index, + 1 for the
    top cube), -1 elsewhere, each colour judged by its own sentence's constraint."""
    from adapters.kuka.instructions import planner_text, role_spans
    from film_pip.models.pipeline_pip import PIPPipeline
    from film_pip.reader_pretraining import token_roles

    sentences, constraints = ["Put red under blue", "The green cube goes on red."], [("blue", "red"), ("green", "red")]
    text = planner_text(sentences, constraints, "language")
    pipe = PIPPipeline.create(tiny_model_cfg, minilm_encoder, ["red cube"], (8, 8))
    roles = token_roles(pipe, [text], [role_spans(sentences, constraints)])[0]
    words = minilm_encoder.tokenizer.convert_ids_to_tokens(minilm_encoder.tokenizer(text)["input_ids"])
    assert {w: [r for w2, r in zip(words, roles.tolist()) if w2 == w] for w in ("red", "blue", "green", "put")} == {
        "red": [0, 0], "blue": [5], "green": [3], "put": [-1]}

