import numpy as np
import pytest
import torch

from adapters.compile.generator import generate_episodes
from adapters.compile.task import CompileTask
from adapters.compile.world import CompileWorld, CompileWorldConfig
from film_pip.config import DataConfig, PIPModelSection
from film_pip.models.pipeline_pip import PIPPipeline
from film_pip.planners.pip import PIPConfig, PIPPlanner
from film_pip.training import diffusion_loss


@pytest.fixture()
def tiny_data():
    world = CompileWorld(CompileWorldConfig(size=(8, 8)))
    return world.training_set(DataConfig(episodes=32, seed=0, phrasings="train"))


def _pipe(cfg, encoder, data):
    return PIPPipeline.create(cfg, encoder, data.vocabulary, data.size)


def test_tiny_unet_loss_falls(tiny_model_cfg, onehot_encoder, tiny_data):
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    opt = torch.optim.AdamW(pipe.unet.parameters(), lr=3e-3)
    idx = torch.arange(16)
    losses = []
    for step in range(30):
        gen = torch.Generator().manual_seed(step % 2)  # two fixed noise draws
        loss = diffusion_loss(pipe, tiny_data, idx, gen, 4.0, torch.device("cpu"))
        loss.backward()
        opt.step()
        opt.zero_grad()
        losses.append(loss.item())
    assert np.mean(losses[-5:]) < 0.6 * np.mean(losses[:5])


def test_canvas_is_concatenated_never_denoised(tiny_model_cfg, onehot_encoder, tiny_data):
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    seen = []
    pipe.unet.register_forward_pre_hook(lambda m, args: seen.append(args[0].clone()))
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    out, calls = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=3)
    canvas = pipe.encode_canvas(ids)
    assert calls == 3 and out.shape == (2, 2, 8, 8)
    assert pipe.unet.config.in_channels == canvas.shape[1] + 2 and pipe.unet.config.out_channels == 2
    for x in seen:  # every step sees the same, untouched canvas in front of the noisy plan
        assert torch.equal(x[:, : canvas.shape[1]], canvas)
    assert not torch.equal(seen[0][:, canvas.shape[1]:], seen[-1][:, canvas.shape[1]:])


@pytest.mark.parametrize("fp16", [False, True])
def test_save_load_round_trip_gives_identical_plans(tmp_path, tiny_model_cfg, onehot_encoder, tiny_data, fp16):
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    if fp16:  # what is shipped is fp16: compare against the same rounding
        pipe.unet = pipe.unet.half().float()
    pipe.save_pretrained(tmp_path / "ckpt", fp16=fp16)
    assert (tmp_path / "ckpt" / "unet" / "diffusion_pytorch_model.safetensors").is_file()
    assert not list((tmp_path / "ckpt").rglob("*.bin")) and not list((tmp_path / "ckpt").rglob("*.pt"))
    loaded = PIPPipeline.from_pretrained(tmp_path / "ckpt")
    ep = generate_episodes("mo1g", 3, seed=4, size=(8, 8))
    reqs = [CompileTask(e).plan_request() for e in ep]
    a = PIPPlanner(PIPConfig(num_inference_steps=4, seed=9), pipeline=pipe).plan_batch(reqs)
    b = PIPPlanner(PIPConfig(num_inference_steps=4, seed=9), pipeline=loaded).plan_batch(reqs)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.raw, y.raw)
        assert x.actions == y.actions


@pytest.mark.parametrize("scheduler", ["ddim", "dpm", "unipc"])
def test_any_step_count_and_solver(tiny_model_cfg, onehot_encoder, tiny_data, scheduler):
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    ids = torch.from_numpy(tiny_data.labels[:1].astype("int64"))
    for steps in (1, 3, 7):
        out, calls = pipe(ids, ["Go to the apple."], num_inference_steps=steps, scheduler=scheduler)
        assert calls == steps and torch.isfinite(out).all()


def test_warm_start_runs_fewer_steps(tiny_model_cfg, onehot_encoder, tiny_data):
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    cold, calls = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=10)
    warm, warm_calls = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=10, init=cold, strength=0.3)
    assert calls == 10 and warm_calls == 3


def test_unseen_object_name_is_embedded_not_rejected(tiny_model_cfg, minilm_encoder, tiny_data):
    pipe = _pipe(tiny_model_cfg, minilm_encoder, tiny_data)
    ep = generate_episodes("mo1g", 1, seed=2, size=(8, 8), vocabulary=["kiwi", "mango", "papaya", "fig",
                                                                        "lime", "pear", "plum", "date"])[0]
    plan = PIPPlanner(PIPConfig(num_inference_steps=2), pipeline=pipe).plan(CompileTask(ep).plan_request())
    assert "kiwi" in pipe.vocabulary and plan.waypoints


def test_paper_layout_is_a_valid_config():
    from film_pip.models.modeling_pip import build_unet

    cfg = PIPModelSection(block_out_channels=[256, 512, 1024], cross_attention_dim=1024, attention_head_dim=8)
    with torch.device("meta"):
        unet = build_unet(cfg, label_dim=512, token_dim=512, sample_size=48)
    assert unet.config.in_channels == 514 and unet.config.out_channels == 2
    assert unet.config.encoder_hid_dim == 512 and unet.config.cross_attention_dim == 1024


def test_ablations_build_and_sample(onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    for change in ({"goal_channel": False}, {"map_input": "vector"}):
        cfg = PIPModelSection(**{**TINY_MODEL, **change})
        pipe = _pipe(cfg, onehot_encoder, tiny_data)
        ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
        out, _ = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=2)
        assert out.shape[1] == (1 if change.get("goal_channel") is False else 2)
        loss = diffusion_loss(pipe, tiny_data, torch.arange(4), torch.Generator().manual_seed(0), 4.0,
                              torch.device("cpu"))
        loss.backward()


def test_canvas_projection_trains_saves_and_reloads(tmp_path, onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    cfg = PIPModelSection(**{**TINY_MODEL, "canvas_channels": 3})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    assert pipe.unet.config.in_channels == 3 + 2
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    assert pipe.encode_canvas(ids).shape[1] == 3
    loss = diffusion_loss(pipe, tiny_data, torch.arange(4), torch.Generator().manual_seed(0), 4.0,
                          torch.device("cpu"))
    loss.backward()
    assert pipe.canvas_projection.proj.weight.grad.abs().sum() > 0
    pipe.save_pretrained(tmp_path / "ckpt")
    loaded = PIPPipeline.from_pretrained(tmp_path / "ckpt")
    assert loaded.canvas_projection is not None
    a, _ = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    b, _ = loaded(ids, ["Go to the apple."] * 2, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(a, b)


def test_text_film_conditions_every_resnet_and_round_trips(tmp_path, onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    cfg = PIPModelSection(**{**TINY_MODEL, "text_film": True})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    assert pipe.unet.config.class_embed_type == "projection"
    assert pipe.unet.config.resnet_time_scale_shift == "scale_shift"
    loss = diffusion_loss(pipe, tiny_data, torch.arange(4), torch.Generator().manual_seed(0), 4.0,
                          torch.device("cpu"))
    loss.backward()
    assert pipe.unet.class_embedding.linear_1.weight.grad.abs().sum() > 0
    seen = []
    pipe.unet.class_embedding.register_forward_hook(lambda m, args, out: seen.append(args[0].clone()))
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    pipe(ids, ["apple", "apple carrot"], num_inference_steps=1)
    # the masked mean of the tokens: one word, then the average of two
    torch.testing.assert_close(seen[0][0], onehot_encoder.embed_text(["apple"])[0][0, 0])
    two = onehot_encoder.embed_text(["apple carrot"])[0][0]
    assert two.shape[0] == 2
    torch.testing.assert_close(seen[0][1], two.mean(0))
    pipe.save_pretrained(tmp_path / "ckpt")
    loaded = PIPPipeline.from_pretrained(tmp_path / "ckpt")
    a, _ = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    b, _ = loaded(ids, ["Go to the apple."] * 2, num_inference_steps=2, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(a, b)


def test_token_center_subtracts_the_training_mean_and_is_saved(tmp_path, onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    cfg = PIPModelSection(**{**TINY_MODEL, "token_center": True, "token_scale": 2.0, "text_film": True})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    tokens, mask = pipe.encode_instructions(["apple"])
    with pytest.raises(ValueError, match="fit_token_mean"):  # never silently uncentred
        pipe.condition(torch.zeros(1, 1, 8, 8), tokens, mask)
    pipe.fit_token_mean(["apple", "carrot"])
    torch.testing.assert_close(pipe.token_mean, onehot_encoder.embed_text(["apple carrot"])[0][0].mean(0))
    tokens, mask = pipe.encode_instructions(["apple"])
    _, cond = pipe.condition(torch.zeros(1, 1, 8, 8), tokens, mask)
    torch.testing.assert_close(cond["encoder_hidden_states"][0, 0], 2.0 * (tokens[0, 0] - pipe.token_mean))
    pipe.save_pretrained(tmp_path / "ckpt")
    torch.testing.assert_close(PIPPipeline.from_pretrained(tmp_path / "ckpt").token_mean, pipe.token_mean)


def test_whitening_evens_out_the_variances_and_keeps_the_rms():
    from film_pip.models.pipeline_pip import whitening_matrix

    g = torch.Generator().manual_seed(0)
    x = torch.randn(4000, 3, generator=g) * torch.tensor([10.0, 1.0, 0.1])
    x = x - x.mean(0)
    y = x @ whitening_matrix(x, 1e-6)
    spread = y.var(0)
    assert float(spread.max() / spread.min()) < 1.1  # 10000 : 1 before
    torch.testing.assert_close(y.pow(2).sum(-1).mean(), x.pow(2).sum(-1).mean(), rtol=1e-4, atol=0)
    # a ridge of 1 % of the largest variance (100) caps the weakest direction's gain (variance 0.01) at
    # sqrt(101 / 1.01) = 10 times the strongest's: their spreads go from 1 : 100 to about 1 : 10
    ridged = (x @ whitening_matrix(x, 0.01)).std(0)
    assert 0.08 < float(ridged[2] / ridged[0]) < 0.12


def test_token_whiten_needs_centring_is_fitted_and_is_saved(tmp_path, onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    with pytest.raises(ValueError, match="token_center"):
        PIPModelSection(**{**TINY_MODEL, "token_whiten": 0.01})
    cfg = PIPModelSection(**{**TINY_MODEL, "token_center": True, "token_whiten": 0.01})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    pipe.token_mean = torch.zeros(onehot_encoder.token_dim)
    tokens, mask = pipe.encode_instructions(["apple"])
    with pytest.raises(ValueError, match="no whitening yet"):  # never silently unwhitened
        pipe.condition(torch.zeros(1, 1, 8, 8), tokens, mask)
    pipe.fit_token_mean(["apple apple apple banana", "carrot"])  # three tokens of unequal frequency
    assert pipe.token_whitening.shape == (onehot_encoder.token_dim, onehot_encoder.token_dim)
    _, cond = pipe.condition(torch.zeros(1, 1, 8, 8), tokens, mask)
    centred = tokens[0, 0] - pipe.token_mean
    torch.testing.assert_close(cond["encoder_hidden_states"][0, 0], centred @ pipe.token_whitening)
    assert not torch.allclose(cond["encoder_hidden_states"][0, 0], centred)
    pipe.save_pretrained(tmp_path / "ckpt")
    loaded = PIPPipeline.from_pretrained(tmp_path / "ckpt")
    torch.testing.assert_close(loaded.token_whitening, pipe.token_whitening)
    pipe.save_pretrained(tmp_path / "half", fp16=True)  # shipped checkpoints: fp16, read back as float32
    half = PIPPipeline.from_pretrained(tmp_path / "half").token_whitening
    assert half.dtype == torch.float32
    torch.testing.assert_close(half, pipe.token_whitening, rtol=1e-3, atol=1e-4)
    # a centring kept from train.init_from stays; only the whitening is fitted around it
    kept = pipe.token_mean.clone() + 0.25
    pipe.token_mean, pipe.token_whitening = kept.clone(), None
    pipe.fit_token_whitening(["apple apple apple banana", "carrot"])
    assert torch.equal(pipe.token_mean, kept) and pipe.token_whitening is not None


def test_label_center_shifts_every_label_by_the_training_mean(tmp_path, onehot_encoder, tiny_data):
    from tests.conftest import TINY_MODEL

    cfg = PIPModelSection(**{**TINY_MODEL, "label_center": True})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    torch.testing.assert_close(pipe.label_mean, pipe.label_table.mean(0))
    ids = pipe.label_ids(["apple", "kiwi"])  # kiwi: a name added after training, shifted by the same mean
    canvas = pipe.encode_canvas(ids.view(1, 1, 2))[0, :, 0]
    want = (pipe.label_table[ids] - pipe.label_mean) * pipe.canvas_scale
    torch.testing.assert_close(canvas.T, want)
    pipe.save_pretrained(tmp_path / "ckpt")
    loaded = PIPPipeline.from_pretrained(tmp_path / "ckpt")
    torch.testing.assert_close(loaded.label_mean, pipe.label_mean)
    assert loaded.canvas_scale == pipe.canvas_scale


def test_regression_objective_is_one_deterministic_pass_and_learns(tiny_model_cfg, onehot_encoder, tiny_data):
    """The BC baseline: the same network, trained to map the canvas to the plan without noise."""
    with pytest.raises(ValueError, match="prediction_type: sample"):
        PIPModelSection(objective="regression", prediction_type="epsilon")
    cfg = tiny_model_cfg.model_copy(update={"objective": "regression"})
    pipe = _pipe(cfg, onehot_encoder, tiny_data)
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    a, calls = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=5, generator=torch.Generator().manual_seed(1))
    b, _ = pipe(ids, ["Go to the apple."] * 2, num_inference_steps=5, generator=torch.Generator().manual_seed(2))
    assert calls == 1 and torch.equal(a, b)  # no noise: the seed does not matter
    opt = torch.optim.AdamW(pipe.unet.parameters(), lr=3e-3)
    losses = []
    for step in range(30):
        loss = diffusion_loss(pipe, tiny_data, torch.arange(16), torch.Generator().manual_seed(step), 4.0,
                              torch.device("cpu"))
        loss.backward()
        opt.step()
        opt.zero_grad()
        losses.append(loss.item())
    assert np.mean(losses[-5:]) < 0.6 * np.mean(losses[:5])


def test_offpath_states_are_labelled_from_where_the_agent_stands():
    from film_pip.grid import bfs_distances

    world = CompileWorld(CompileWorldConfig(setting="p-mo2g"))
    base = world.training_set(DataConfig(episodes=20, seed=0))
    more = world.training_set(DataConfig(episodes=20, seed=0, offpath_states=2))
    assert len(more) > len(base)
    agent_id = more.vocabulary.index("agent")
    obstacle_id = more.vocabulary.index("obstacle")
    for labels, path in zip(more.labels, more.path):
        start = tuple(int(v) for v in np.argwhere(labels == agent_id)[0])
        assert path[start] == 1  # every route starts where the agent is
        cells = {tuple(c) for c in np.argwhere(path == 1)}
        assert not any(labels[c] == obstacle_id for c in cells)
        dist = bfs_distances(path.astype(bool), start)
        assert all(dist[c] >= 0 for c in cells)  # one connected route


def test_agent_frame_checkpoint_plans_the_same_on_a_turned_map(tiny_model_cfg, onehot_encoder):
    """canvas_frame: agent turns the canvas to the heading, so a map turned a quarter with the agent
    turned with it gets the same plan, turned; the map frame would paint another plan."""
    from film_pip.types import PlanRequest

    names = ["free", "obstacle", "agent", "unknown", "apple"]
    rng = np.random.default_rng(1)
    labels = rng.choice([0, 0, 0, 1, 4], size=(16, 16))
    labels[3, 5] = 2
    turned = np.rot90(labels).copy()

    def request(grid, agent, heading):
        return PlanRequest(labels=grid, label_names=names, passable=grid != 1, agent=agent,
                           instruction="go to the apple", heading=heading)

    a, b = request(labels, (3, 5), 0), request(turned, (16 - 1 - 5, 3), 270)  # +col turns into -row
    paths = {}
    for frame in ("agent", "map"):
        pipe = PIPPipeline.create(tiny_model_cfg, onehot_encoder, ["apple"], (16, 16),
                                  meta={"world": {"canvas_frame": frame}})
        planner = PIPPlanner(PIPConfig(num_inference_steps=2), pipeline=pipe)
        planner.reset()
        pa = planner.plan(a).path_map
        planner.reset()
        paths[frame] = (np.rot90(pa), planner.plan(b).path_map)
    np.testing.assert_allclose(*paths["agent"], atol=1e-5)
    assert np.abs(paths["map"][0] - paths["map"][1]).max() > 1e-3
    with pytest.raises(ValueError, match="heading"):  # the agent frame without a heading
        PIPPlanner(PIPConfig(num_inference_steps=2), pipeline=PIPPipeline.create(
            tiny_model_cfg, onehot_encoder, ["apple"], (16, 16), meta={"world": {"canvas_frame": "agent"}})
        ).plan(request(labels, (3, 5), None))


def test_timestep_bias_later_draws_the_noisiest_timesteps_more_often():
    from film_pip.config import TrainConfig
    from film_pip.training import timestep_weights

    assert timestep_weights(TrainConfig(), 100) is None
    w = timestep_weights(TrainConfig(timestep_bias="later", timestep_bias_multiplier=9.0,
                                     timestep_bias_portion=0.1), 100)
    assert w.shape == (100,) and torch.isclose(w.sum(), torch.tensor(1.0))
    assert torch.allclose(w[90:], torch.full((10,), 9 / 180)) and torch.allclose(w[:90], torch.full((90,), 1 / 180))
    early = timestep_weights(TrainConfig(timestep_bias="earlier", timestep_bias_multiplier=9.0,
                                         timestep_bias_portion=0.1), 100)
    assert early[0] > early[-1]
    t = torch.multinomial(w, 20000, replacement=True, generator=torch.Generator().manual_seed(0))
    assert 0.45 < (t >= 90).float().mean().item() < 0.55


def test_regression_warmup_trains_a_diffusion_model_without_noise(tiny_model_cfg, onehot_encoder, tiny_data):
    """``train.regression_warmup_steps``: a diffusion model's loss on the one-pass objective draws no noise."""
    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    idx, cpu = torch.arange(8), torch.device("cpu")
    with torch.no_grad():
        warm = [diffusion_loss(pipe, tiny_data, idx, torch.Generator().manual_seed(s), 4.0, cpu, regression=True)
                for s in (1, 2)]
        noisy = [diffusion_loss(pipe, tiny_data, idx, torch.Generator().manual_seed(s), 4.0, cpu) for s in (1, 2)]
    torch.testing.assert_close(warm[0], warm[1])
    assert not torch.isclose(noisy[0], noisy[1])


def test_training_flushes_denormals_and_leaves_the_process_as_it_was():
    """Flushing speeds up late training on x86; the mode is process-wide, so it must end with it."""
    from film_pip.training import flushed_denormals

    def tiny() -> float:
        return (torch.tensor([1e-39]) * 1.0).item()

    assert tiny() != 0.0
    with flushed_denormals():
        assert tiny() == 0.0
    assert tiny() != 0.0


def test_guidance_moves_the_plan_away_from_the_unconditional_one(tiny_model_cfg, onehot_encoder, tiny_data):
    """One DDIM step from noise gives the clipped predicted plan, linear in the UNet's output: guided
    at scale w it is u + w (c - u) for the plans c with the instruction and u with the empty one."""
    from film_pip.models.pipeline_pip import UNCONDITIONAL

    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    ids = torch.from_numpy(tiny_data.labels[:2].astype("int64"))
    text = ["Go to the apple.", "Go to the bowl."]
    run = lambda texts, scale: pipe(ids, texts, 1, generator=torch.Generator().manual_seed(3),  # noqa: E731
                                    guidance_scale=scale)[0]
    c, u, guided = run(text, 1.0), run([UNCONDITIONAL] * 2, 1.0), run(text, 3.0)
    expected = u + 3.0 * (c - u)
    inside = (c.abs() < 0.999) & (u.abs() < 0.999) & (expected.abs() < 0.999)
    assert inside.sum() > 20 and not torch.equal(c, u)
    torch.testing.assert_close(guided[inside], expected[inside], atol=1e-4, rtol=1e-4)
    assert torch.equal(run(text, 1.0), c)  # scale 1 is the plain plan


def test_instruction_dropout_trains_on_the_empty_instruction(tiny_model_cfg, onehot_encoder, tiny_data):
    from film_pip.models.pipeline_pip import UNCONDITIONAL

    pipe = _pipe(tiny_model_cfg, onehot_encoder, tiny_data)
    seen: list[str] = []
    encode = pipe.encode_instructions
    pipe.encode_instructions = lambda texts: (seen.extend(texts), encode(texts))[1]
    idx, cpu = torch.arange(32), torch.device("cpu")
    plain = diffusion_loss(pipe, tiny_data, idx, torch.Generator().manual_seed(0), 4.0, cpu)
    assert UNCONDITIONAL not in seen
    same = diffusion_loss(pipe, tiny_data, idx, torch.Generator().manual_seed(0), 4.0, cpu, instruction_dropout=0.0)
    assert torch.equal(plain, same)  # no dropout draws nothing more: older runs reproduce
    seen.clear()
    diffusion_loss(pipe, tiny_data, idx, torch.Generator().manual_seed(0), 4.0, cpu, instruction_dropout=0.5)
    assert 4 <= seen.count(UNCONDITIONAL) <= 28 and len(seen) == 32


def test_sentence_tokens_encode_each_sentence_alone(tiny_model_cfg, minilm_encoder, tiny_data):
    """With ``model.sentence_tokens`` a two-sentence instruction's tokens are each sentence's own
    tokens, joined: the second sentence's colour no longer carries the first one's context."""
    from film_pip.models.pipeline_pip import split_sentences

    text = "Stack yellow cube below red cube. Stack blue cube on top of green cube."
    assert split_sentences(text) == ["Stack yellow cube below red cube.", "Stack blue cube on top of green cube."]
    joint = _pipe(tiny_model_cfg, minilm_encoder, tiny_data)
    alone = _pipe(tiny_model_cfg.model_copy(update={"sentence_tokens": True}), minilm_encoder, tiny_data)
    (t, m), (a, am) = joint.encode_instructions([text]), alone.encode_instructions([text, "Go."])
    first, fm = alone.encode_instructions(["Stack yellow cube below red cube."])
    second, sm = alone.encode_instructions(["Stack blue cube on top of green cube."])
    n1, n2 = int(fm.sum()), int(sm.sum())
    assert int(am[0].sum()) == n1 + n2 == int(m.sum()) + 2  # each sentence has its own [CLS] ... [SEP]
    torch.testing.assert_close(a[0, :n1], first[0, :n1])
    torch.testing.assert_close(a[0, n1:n1 + n2], second[0, :n2])
    assert not am[0, n1 + n2:].any() and int(am[1].sum()) == int(joint.encode_instructions(["Go."])[1].sum())
    # in the joint encoding the second sentence's words differ: they attend to the first sentence
    assert (t[0, n1 - 1:n1 - 1 + n2 - 1] - a[0, n1 + 1:n1 + n2]).abs().max() > 1e-2
