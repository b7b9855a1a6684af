"""``film-pip train CONFIG``: fit a PIP planner on a world's expert data.

accelerate runs the loop (CPU here, a GPU where there is one), diffusers' ``EMAModel`` keeps the
weight average that is exported, and the learning rate warms up and then follows a cosine decay.
Every ``checkpoint_every`` steps the full training state is written to ``checkpoint-<step>/`` and
the ``latest`` pointer is swapped atomically, so ``--resume`` after a kill loses at most one
interval. Batches are drawn from a generator seeded by (seed, step): a resumed run sees exactly
the batches the uninterrupted one would have seen.
"""

from __future__ import annotations

import json
import logging
import os
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator

import torch
from accelerate import Accelerator
from diffusers.optimization import get_cosine_schedule_with_warmup
from diffusers.training_utils import EMAModel
from tqdm.auto import tqdm

from film_pip import registry
from film_pip.config import ExperimentConfig, TrainConfig, dump_config, stage_config
from film_pip.data import PlanDataset
from film_pip.models.pipeline_pip import UNCONDITIONAL, PIPPipeline, num_parameters
from film_pip.run_folder import Checkpointer, RunFolderError, open_run_folder, resume_point, trim_log  # noqa: F401
from film_pip.text_encoders import build_text_encoder

logger = logging.getLogger(__name__)


def plan_targets(dataset: PlanDataset, idx: torch.Tensor, channels: int) -> torch.Tensor:
    """(B, P, H, W) training targets in [-1, 1]: the path and (if used) the goal channel."""
    path = torch.from_numpy(dataset.path[idx.numpy()]).float()
    goal = torch.from_numpy(dataset.goal[idx.numpy()].astype("float32"))
    x0 = torch.stack([path, goal], 1)[:, :channels]
    return x0 * 2.0 - 1.0


def timestep_weights(tc: TrainConfig, num_timesteps: int) -> torch.Tensor | None:
    """Sampling weights over the training timesteps, or None for uniform.

    The plan is decided at the first denoising step, from pure noise; at most lower noise levels the
    noisy plan already shows where the path goes, and there the instruction can be ignored. 'later' draws
    the noisiest ``timestep_bias_portion`` of the timesteps ``timestep_bias_multiplier`` times as often.
    """
    if tc.timestep_bias == "none" or tc.timestep_bias_multiplier == 1.0:
        return None
    weights = torch.ones(num_timesteps)
    span = max(1, int(round(num_timesteps * tc.timestep_bias_portion)))
    favoured = slice(num_timesteps - span, None) if tc.timestep_bias == "later" else slice(0, span)
    weights[favoured] *= tc.timestep_bias_multiplier
    return weights / weights.sum()


def diffusion_loss(pipe: PIPPipeline, dataset: PlanDataset, idx: torch.Tensor, generator: torch.Generator,
                   positive_weight: float, device: torch.device,
                   t_weights: torch.Tensor | None = None, regression: bool | None = None,
                   instruction_dropout: float = 0.0) -> torch.Tensor:
    """Weighted MSE of one batch. ``regression`` (default: the model's objective) trains the one-pass
    mapping from zeros at the noisiest timestep, which is the BC baseline and the diffusion warm-up.
    ``instruction_dropout``: that share of the states gets the empty instruction (classifier-free guidance)."""
    sched = pipe.scheduler
    if regression is None:
        regression = pipe.model_cfg.objective == "regression"
    x0 = plan_targets(dataset, idx, pipe.plan_channels).to(device)
    noise = torch.randn(x0.shape, generator=generator).to(device)
    if regression:  # the plan from the canvas and the instruction alone, in one pass
        t = torch.full((x0.shape[0],), pipe.regression_timestep, device=device)
        noisy = torch.zeros_like(x0)
    else:
        if t_weights is None:
            t = torch.randint(0, sched.config.num_train_timesteps, (x0.shape[0],), generator=generator)
        else:
            t = torch.multinomial(t_weights, x0.shape[0], replacement=True, generator=generator)
        t = t.to(device)
        noisy = sched.add_noise(x0, noise, t)
    labels = torch.from_numpy(dataset.labels[idx.numpy()].astype("int64")).to(device)
    canvas = pipe.encode_canvas(labels)
    ids = dataset.instruction_ids[idx.numpy()]
    # behind a phrasing reader (trained on its own steps before) the UNet reads the canonical phrasing that
    # the reader writes; teacher-forced, it reads the data set's own canonical phrasing, the same word
    # pieces once the reader writes right, and no reader pass over every phrasing said (6.5 of the Kuka
    # language planner's minutes)
    texts = [dataset.instructions[i] for i in ids]
    forced = pipe.phrasing_reader is not None and bool(dataset.instruction_canonical)
    if forced:  # a state without a canonical phrasing reads what the reader writes, as it will in planning
        canonical = dataset.instruction_canonical
        written = iter(pipe.read_phrasings([t for i, t in zip(ids, texts) if not canonical[i]]))
        texts = [canonical[i] or next(written) for i in ids]
    if instruction_dropout > 0:
        dropped = torch.rand(len(texts), generator=generator) < instruction_dropout
        texts = [UNCONDITIONAL if d else t for t, d in zip(texts, dropped.tolist())]
    tokens, mask = (pipe.embed_instructions if forced else pipe.encode_instructions)(texts)
    spatial, cond = pipe.condition(canvas, tokens.to(device), mask.to(device))
    pred = pipe.unet(pipe.denoise_step_input(spatial, noisy), t, **cond).sample
    kind = sched.config.prediction_type
    target = {"sample": x0, "epsilon": noise}.get(kind)
    if target is None:
        target = sched.get_velocity(x0, noise, t)
    # path and goal cells are a few percent of the grid; weight them up so they are not ignored
    weight = 1.0 + positive_weight * (x0 > -0.9).float()
    return (weight * (pred.float() - target) ** 2).mean()


def load_or_build_dataset(cfg: ExperimentConfig, world: Any, out: Path, log: Callable,
                          name: str = "dataset") -> PlanDataset:
    """The expert dataset is cached in the run folder (``name``), keyed by the world and data sections."""
    key = json.dumps({"world": cfg.world.model_dump(mode="json"), "data": cfg.data.model_dump(mode="json")},
                     sort_keys=True)
    cache = out / name
    if (cache / "key.json").is_file() and (cache / "key.json").read_text() == key:
        return PlanDataset.load(cache)
    started = time.perf_counter()
    dataset = world.training_set(cfg.data, log=log)
    dataset.save(cache)
    (cache / "key.json").write_text(key)
    log(f"built {len(dataset)} training states in {time.perf_counter() - started:.1f}s "
        f"({len(dataset.instructions)} distinct instructions)")
    return dataset


def run_defaults(cfg: ExperimentConfig) -> dict:
    """How the config ran its planner, kept in the checkpoint so that a command with no config (``demo``)
    plans as the config would."""
    return {"planner": cfg.planner.model_dump(mode="json", exclude={"checkpoint"}),
            "onthefly": cfg.onthefly.model_dump(mode="json")}


def stage_datasets(cfg: ExperimentConfig, final: PlanDataset, out: Path,
                   log: Callable) -> list[tuple[int, PlanDataset]]:
    """(end step, dataset) of each ``train.stages`` stage, then of the config's own data up to max_steps."""
    schedule, end = [], 0
    for k, stage in enumerate(cfg.train.stages):
        scfg = stage_config(cfg, k)
        world = registry.worlds.get(scfg.world.type)(scfg.world)
        log(f"stage {k}: {stage.steps} steps on {stage.world or ''} {stage.data or ''}".rstrip())
        ds = load_or_build_dataset(scfg, world, out, log, name=f"dataset-stage-{k}")
        if ds.vocabulary != final.vocabulary or ds.size != final.size:
            raise ValueError(f"train.stages[{k}]: its maps have another label vocabulary or size than the "
                             "final stage's; one network cannot train on both")
        end += stage.steps
        schedule.append((end, ds))
    schedule.append((cfg.train.max_steps, final))
    return schedule


def _average_gradients(params: list[torch.nn.Parameter]) -> None:
    """The mean gradient over the processes, in one all-reduce of every gradient laid end to end."""
    import torch.distributed as dist

    grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in params]
    flat = torch.cat([g.reshape(-1) for g in grads])
    dist.all_reduce(flat)
    flat /= dist.get_world_size()
    offset = 0
    for p, g in zip(params, grads):
        p.grad = flat[offset: offset + g.numel()].view_as(g).clone()
        offset += g.numel()


def _run_log(out: Path, main_process: bool):
    """The run's ``log.jsonl``, appended to; for a process other than the main one, nowhere."""
    return open(out / "log.jsonl", "a") if main_process else open(os.devnull, "w")


def _quiet(_: str) -> None:
    """The log of a process other than the main one."""


def init_weights(pipe: PIPPipeline, spec: str, log: Callable[[str], None] = print) -> None:
    """Copy a trained checkpoint's network weights into ``pipe`` (fine-tuning, curricula)."""
    from film_pip.planners.pip import resolve_checkpoint

    source = PIPPipeline.from_pretrained(resolve_checkpoint(spec))
    ours, theirs = pipe.components(), source.components()
    if "phrasing_reader" not in theirs:  # trained here, in front of the source's networks
        ours.pop("phrasing_reader", None)
    for name in sorted(set(ours) ^ set(theirs)):
        raise ValueError(f"train.init_from={spec!r}: it has {'no ' if name in ours else ''}{name}, "
                         "this model does" + ("" if name in ours else " not"))
    for name, module in ours.items():
        other = theirs[name]
        if name == "phrasing_reader":  # its output length and words come from the source's canonical phrasing
            module.set_geometry(other.config.tokens_per_sentence, other.config.vocabulary or [])
        try:
            module.load_state_dict({k: v.float() for k, v in other.state_dict().items()})
        except RuntimeError as err:
            first = str(err).strip().splitlines()[1] if "\n" in str(err) else str(err)
            raise ValueError(f"train.init_from={spec!r}: its {name} has another architecture ({first.strip()})") from None
    if pipe.model_cfg.token_center and source.token_mean is not None:
        # refitted on other instructions, the centring moves every token the source network reads: the
        # Kuka SI planner fell from 100 to 21 % satisfied on its own templates that way (NOTES)
        pipe.token_mean = source.token_mean.clone()
        if pipe.model_cfg.token_whiten is not None and source.token_whitening is not None:
            pipe.token_whitening = source.token_whitening.clone()
    log(f"initialised from {spec}" + (" (its token centring kept)" if source.token_mean is not None else ""))


@contextmanager
def flushed_denormals() -> Iterator[None]:
    """Compute with denormal floats flushed to zero, then restore what the process had.

    Tiny values late in training turn denormal, and x86 CPUs compute on those many times slower (the
    replica detector: 3.3 steps/s at step 500, 1.1 at step 2000, 4.6 again with the flush). The mode
    is process-wide, so it must not outlive the training (hypothesis, for one, refuses to run under it).
    """
    before = (torch.tensor([1e-39]) * 1.0).item() == 0.0  # a denormal survives unless flushing is on
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(before)


def train(cfg: ExperimentConfig, resume: bool = False, log: Callable[[str], None] = print,
          progress: bool = True, overwrite: bool = False) -> Path:
    """Train, export the EMA weights to ``<output_dir>/final`` (fp16) and return that path."""
    with flushed_denormals():
        return _train(cfg, resume, log, progress, overwrite)


def _train(cfg: ExperimentConfig, resume: bool, log: Callable[[str], None], progress: bool,
           overwrite: bool = False) -> Path:
    tc = cfg.train
    if tc.target == "world":  # e.g. a perception module of the world; the core does not know it
        world = registry.worlds.get(cfg.world.type)(cfg.world)
        world.require("train", "train (train.target: world)")
        return world.train(cfg, resume=resume, log=log, progress=progress)
    planner_cls = registry.planners.get(cfg.planner.type)
    trainer = getattr(planner_cls, "trainer", None)  # the Table 2 baselines train in their own loops
    if trainer == "d3rlpy":
        from film_pip.offline_training import train_offline

        return train_offline(cfg, planner_cls, resume=resume, overwrite=overwrite, log=log, progress=progress)
    if trainer == "diffusion_1d":
        from film_pip.diffusion_1d_training import train_diffusion_1d

        return train_diffusion_1d(cfg, planner_cls, resume=resume, overwrite=overwrite, log=log, progress=progress)
    if tc.num_threads:
        torch.set_num_threads(tc.num_threads)
    torch.manual_seed(tc.seed)
    # one process, or one of N (torchrun / accelerate launch; gloo on CPU): only the main one writes
    accelerator = Accelerator(mixed_precision=tc.mixed_precision, cpu=not torch.cuda.is_available())
    main_process, processes, rank = accelerator.is_main_process, accelerator.num_processes, accelerator.process_index
    if processes > 1 and accelerator.device.type == "cpu":  # the cores shared out, not oversubscribed
        local = int(os.environ.get("LOCAL_WORLD_SIZE", processes))
        torch.set_num_threads(max(1, min(tc.num_threads or 10**6, (os.cpu_count() or 1) // local)))
    if not main_process:
        log = _quiet
        progress = False
    out = Path(tc.output_dir)
    if main_process:
        open_run_folder(out, dump_config(cfg), resume, overwrite, log)
    accelerator.wait_for_everyone()
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    with accelerator.main_process_first():  # the main process builds the cached data set, the others read it
        dataset = load_or_build_dataset(cfg, world, out, log)
        schedule = stage_datasets(cfg, dataset, out, log)
    learning_rate = tc.learning_rate * (processes if tc.lr_scaling == "linear" else 1)
    if processes > 1:
        log(f"{processes} processes x batch {tc.batch_size} = effective batch {processes * tc.batch_size}; "
            f"learning rate {tc.learning_rate:g} -> {learning_rate:g} (train.lr_scaling: {tc.lr_scaling})")
    encoder = build_text_encoder(cfg.text_encoder)
    pipe = PIPPipeline.create(cfg.model, encoder, dataset.vocabulary, dataset.size,
                              meta={"world": cfg.world.model_dump(mode="json"), "run": run_defaults(cfg)})
    if tc.init_from:
        init_weights(pipe, tc.init_from, log)
    instructions = list(dict.fromkeys(t for _, ds in schedule for t in ds.instructions))
    # behind a phrasing reader the UNet reads the canonical phrasings the reader writes, never the
    # instructions as said (the reader embeds its sentences itself): 20,000 grammar instructions took
    # 4 of the Kuka language planner's minutes to encode for nothing
    read = [c for c in dataset.instruction_canonical or [] if c] if pipe.phrasing_reader else []
    pipe.embed_instructions(read or instructions)  # every distinct instruction, once
    if cfg.model.token_center and pipe.token_mean is None:
        pipe.fit_token_mean(read or instructions)
    elif cfg.model.token_whiten is not None and pipe.token_whitening is None:
        pipe.fit_token_whitening(read or instructions)  # around the centring kept from train.init_from
    frozen = set(tc.freeze)
    if frozen - set(pipe.components()):
        raise ValueError(f"train.freeze: {sorted(frozen - set(pipe.components()))} is not a part of this model "
                         f"(its parts: {', '.join(pipe.components())})")
    for name, module in pipe.components().items():
        module.requires_grad_(name not in frozen)
    # the phrasing reader writes word pieces, through which no gradient passes: it trains on its own steps
    params = [p for name, m in pipe.components().items() if name not in frozen | {"phrasing_reader"}
              for p in m.parameters()]
    optimizer = torch.optim.AdamW(params, lr=learning_rate, weight_decay=tc.weight_decay)
    lr_scheduler = get_cosine_schedule_with_warmup(optimizer, tc.warmup_steps, tc.max_steps)
    ema = EMAModel(params, decay=tc.ema_decay)
    # the schedule is stepped once per step, whatever the process count: accelerate's prepared scheduler
    # steps N times per step with N processes, which ran a two-process cosine to zero at half its steps
    optimizer = accelerator.prepare(optimizer)
    for name, module in pipe.components().items():
        # with N processes the networks stay as they are (their gradients are averaged after each
        # backward, _average_gradients), so the pipeline reads their attributes as in one process
        setattr(pipe, name, accelerator.prepare(module) if processes == 1 else module.to(accelerator.device))
    device = accelerator.device
    ema.to(device)

    t_weights = timestep_weights(tc, pipe.scheduler.config.num_train_timesteps)
    ckpt = Checkpointer(out)
    start, wall_before = 0, 0.0
    if resume:
        modules = [accelerator.unwrap_model(m) for m in pipe.trainable_modules()]
        start, wall_before = resume_point(ckpt, lambda p: ckpt.load(p, modules, optimizer, lr_scheduler, ema), log,
                                          out / "log.jsonl" if main_process else None)
    log(f"{num_parameters(pipe) / 1e6:.2f} M parameters, "
        f"{' then '.join(str(len(ds)) for _, ds in schedule)} states, device {device}")
    if tc.reader_pretrain_steps and start == 0:  # a resumed run has the pretrained reader in its checkpoint
        from film_pip.reader_pretraining import pretrain_reader

        result = pretrain_reader(pipe, dataset, tc.reader_pretrain_steps, 64, tc.learning_rate, tc.seed, log,
                                 progress)
        ema = EMAModel(params, decay=tc.ema_decay)  # the average starts from the pretrained reader
        ema.to(device)
        with _run_log(out, main_process) as f:
            f.write(json.dumps({"reader_pretrain": result}) + "\n")

    reader_seconds = None
    if tc.phrasing_reader_steps and start == 0:  # a resumed run has the trained reader in its checkpoint
        from film_pip.phrasing_distillation import distill_phrasing_reader

        result = distill_phrasing_reader(pipe, dataset, tc.phrasing_reader_steps, tc.phrasing_reader_batch_size,
                                         tc.phrasing_reader_learning_rate, tc.seed, log, progress)
        reader_seconds = result["wall_seconds"]
        ema = EMAModel(params, decay=tc.ema_decay)
        ema.to(device)
        with _run_log(out, main_process) as f:
            f.write(json.dumps({"phrasing_reader": result}) + "\n")
            if tc.eval_every and main_process:
                log(f"phrasing reader trained: evaluating on {tc.eval_episodes} held-out episodes")
                metrics = _eval_ema(pipe, ema, params, world, cfg)
                f.write(json.dumps({"eval": {"step": 0, "after": "phrasing_reader", "wall_seconds": reader_seconds,
                                             **metrics}}) + "\n")
                log("phrasing reader: " + ", ".join(f"{k} {v}" for k, v in metrics.items()))

    log_file = _run_log(out, main_process)
    started = time.perf_counter() - wall_before
    bar = tqdm(range(start, tc.max_steps), initial=start, total=tc.max_steps, desc="train",
               disable=not progress, dynamic_ncols=True)
    for step in bar:
        for m in pipe.trainable_modules():
            m.train()
        gen = torch.Generator().manual_seed((tc.seed * 1_000_003 + step) * processes + rank)
        dataset = next(ds for end, ds in schedule if step < end)
        # process k of N draws from its own shard of the states (k, k + N, ...); one process, from all
        shard = max(1, (len(dataset) - rank + processes - 1) // processes)
        idx = torch.randint(0, shard, (tc.batch_size,), generator=gen) * processes + rank
        with accelerator.autocast():
            loss = diffusion_loss(pipe, dataset, idx, gen, tc.positive_weight, device, t_weights,
                                  regression=True if step < tc.regression_warmup_steps else None,
                                  instruction_dropout=tc.instruction_dropout)
        accelerator.backward(loss)
        if processes > 1:
            _average_gradients(params)
        optimizer.step()
        lr_scheduler.step()
        optimizer.zero_grad(set_to_none=True)
        ema.step(params)
        done = step + 1
        if done % tc.log_every == 0 or done == tc.max_steps:
            if processes > 1:  # every process reaches this step: the mean loss over their batches
                loss = accelerator.reduce(loss.detach(), reduction="mean")
            record = {"step": done, "loss": round(loss.item(), 6), "lr": lr_scheduler.get_last_lr()[0],
                      "wall_seconds": round(time.perf_counter() - started, 1)}
            log_file.write(json.dumps(record) + "\n")
            log_file.flush()
            bar.set_postfix(loss=f"{loss.item():.4f}")
        if main_process and tc.eval_every and (done % tc.eval_every == 0 or done == tc.max_steps):
            log(f"step {done}: evaluating the EMA weights on {tc.eval_episodes} held-out episodes")
            metrics = _eval_ema(pipe, ema, params, world, cfg)
            record = {"step": done, "wall_seconds": round(time.perf_counter() - started, 1), **metrics}
            log_file.write(json.dumps({"eval": record}) + "\n")
            log_file.flush()
            log(f"step {done}: " + ", ".join(f"{k} {v}" for k, v in metrics.items()))
        if (done % tc.checkpoint_every == 0 or done == tc.max_steps) and main_process:
            ckpt.save(done, [accelerator.unwrap_model(m) for m in pipe.trainable_modules()], optimizer,
                      lr_scheduler, ema, {"wall_seconds": time.perf_counter() - started, "processes": processes})
        if processes > 1 and (done % tc.checkpoint_every == 0 or done == tc.max_steps):
            accelerator.wait_for_everyone()  # no process runs ahead of a checkpoint (or an evaluation)
    log_file.close()

    for name, module in pipe.components().items():
        setattr(pipe, name, accelerator.unwrap_model(module))
    ema.copy_to(params)
    pipe.to("cpu")
    pipe.meta["training"] = {"steps": tc.max_steps, "wall_seconds": round(time.perf_counter() - started, 1),
                             "device": str(device), "seed": tc.seed, "states": sum(len(ds) for _, ds in schedule),
                             "stages": [st.steps for st in tc.stages],
                             "phrasing_reader_steps": tc.phrasing_reader_steps,
                             "phrasing_reader_wall_seconds": reader_seconds,
                             "init_from": tc.init_from, "processes": processes,
                             "effective_batch_size": processes * tc.batch_size, "learning_rate": learning_rate}
    final = out / "final"
    if main_process:
        pipe.save_pretrained(final, fp16=True)
        log(f"saved {final}")
    accelerator.wait_for_everyone()
    return final


def _eval_ema(pipe: PIPPipeline, ema: EMAModel, params, world: Any, cfg: ExperimentConfig) -> dict:
    """Held-out executed SR with the EMA weights, for the learning curve."""
    from film_pip.planners.pip import PIPConfig, PIPPlanner

    ema.store(params)
    ema.copy_to(params)
    try:
        for m in pipe.trainable_modules():
            m.eval()
        planner = PIPPlanner(PIPConfig(num_inference_steps=5), pipeline=pipe)
        return world.quick_eval(planner, cfg.train.eval_episodes, seed=10_000 + cfg.data.seed,
                                otf=cfg.onthefly)
    finally:
        ema.restore(params)
