"""``film-pip train`` for a planner that d3rlpy trains (film_pip/planners/offline_rl.py).

The run folder is a PIP run's: ``config.yaml``, ``log.jsonl`` (loss rows, then ``eval`` rows of the learning
curve), ``checkpoint-N`` (d3rlpy's own state file, optimizers included; the newest two kept), ``final``
(fp16 safetensors). The expert data are d3rlpy's HDF5 file, cached in the folder under the world and data
sections' key. d3rlpy's ``fit`` runs the updates, ``train.eval_every`` steps at a time; the learning curve
and the checkpoints come between two calls. A resumed run continues from its newest readable checkpoint;
its sampling stream is d3rlpy's, reseeded from the step, so it is not the uninterrupted run's bit for bit.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Any, Callable

from film_pip import registry
from film_pip.config import ExperimentConfig, dump_config
from film_pip.offline_dataset import expert_dataset, load_dataset, save_dataset
from film_pip.run_folder import Checkpointer, cached, open_run_folder, resume_point


def _metrics_adapter(store: dict):
    """A d3rlpy logger adapter that keeps the epoch's metrics (the losses) for the run's own log."""
    from d3rlpy.logging import NoopAdapter, NoopAdapterFactory

    class Keep(NoopAdapter):
        def write_metric(self, epoch: int, step: int, name: str, value: float) -> None:
            if not name.startswith("time_"):
                store[name] = round(float(value), 6)

    class KeepFactory(NoopAdapterFactory):
        def create(self, algo, experiment_name: str, n_steps_per_epoch: int) -> Keep:
            return Keep()

    return KeepFactory()


def _export(cfg: ExperimentConfig, world: Any, planner_cls: type, log: Callable, observe: Any):
    """The world's expert data as d3rlpy's ``MDPDataset``: the grid moves as ``observe`` sees them (for the
    text row, with the instruction's sentence embedding), or the planner's own export (pick-and-place)."""
    if planner_cls.capability == "expert_rollouts":
        return expert_dataset(world.expert_rollouts(cfg.data, log=log), world.vocabulary(),
                              continuous=planner_cls.continuous, step_reward=cfg.planner.step_reward,
                              observe=observe)
    return planner_cls.export(world, cfg, log)


def _dataset(cfg: ExperimentConfig, world: Any, planner_cls: type, out: Path, log: Callable, observe: Any):
    fields = {"world": cfg.world.model_dump(mode="json"), "data": cfg.data.model_dump(mode="json"),
              "continuous": planner_cls.continuous, "step_reward": cfg.planner.step_reward}
    if planner_cls.capability != "expert_rollouts":  # another kind of data (the grid runs keep their key)
        fields["capability"] = planner_cls.capability
    if observe.text_encoder is not None:  # the text row's observations (the ids runs keep their key)
        fields["text_encoder"] = observe.text_encoder.spec()
    key = json.dumps(fields, sort_keys=True)
    started = time.perf_counter()
    dataset, built = cached(out / "dataset.h5", key, lambda: _export(cfg, world, planner_cls, log, observe),
                            save_dataset, load_dataset)
    if built:
        log(f"built {dataset.transition_count} transitions of {len(dataset.episodes)} expert rollouts in "
            f"{time.perf_counter() - started:.1f}s ({out / 'dataset.h5'})")
    return dataset


def _build(algo: Any, dataset: Any) -> None:
    """``algo.build_with_dataset`` as d3rlpy's own ``fit`` builds: 2.8's ``build_with_dataset`` keeps only
    the first shape of a tuple observation (the text row's pair)."""
    shape = dataset.sample_transition().observation_signature.shape
    algo.create_impl(shape[0] if len(shape) == 1 else shape, dataset.dataset_info.action_size)


def train_offline(cfg: ExperimentConfig, planner_cls: type, resume: bool = False, overwrite: bool = False,
                  log: Callable[[str], None] = print, progress: bool = True) -> Path:
    import d3rlpy
    import structlog

    from film_pip.planners.offline_rl import networks, run_observation, save_algorithm

    # d3rlpy logs every fit's dataset and parameters at info level; the run's own log says what matters
    structlog.configure(wrapper_class=structlog.make_filtering_bound_logger(logging.WARNING))
    tc = cfg.train
    out = open_run_folder(Path(tc.output_dir), dump_config(cfg), resume, overwrite, log)
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    world.require(planner_cls.capability, f"train (planner.type={cfg.planner.type})")
    if tc.num_threads:
        import torch

        torch.set_num_threads(tc.num_threads)
    vocabulary = world.vocabulary()
    observe = run_observation(cfg.planner, cfg.text_encoder, vocabulary)
    extras = {**planner_cls.world_extras(world), **observe.extras()}
    dataset = _dataset(cfg, world, planner_cls, out, log, observe)
    d3rlpy.seed(tc.seed)
    algo = planner_cls.algorithm_config(cfg.planner, vocabulary, tc.batch_size, tc.learning_rate,
                                        **extras).create(device=cfg.planner.device)
    _build(algo, dataset)
    ckpt = Checkpointer(out)
    start, wall_before = 0, 0.0
    if resume:
        def load(path: Path) -> dict:
            algo.load_model(str(path / "d3rlpy_state.pt"))
            return json.loads((path / "state.json").read_text())

        start, wall_before = resume_point(ckpt, load, log, out / "log.jsonl")
    log(f"{cfg.planner.type} ({cfg.planner.size}): {sum(p.numel() for m in networks(algo).values() for p in m.parameters())} "
        f"parameters, {dataset.transition_count} transitions, batch {tc.batch_size}, {tc.max_steps} steps")
    chunk = tc.eval_every or tc.checkpoint_every or tc.max_steps
    started = time.perf_counter()
    step = start
    while step < tc.max_steps:
        n = min(chunk, tc.max_steps - step)
        d3rlpy.seed(tc.seed + step)
        metrics: dict = {}
        algo.fit(dataset, n_steps=n, n_steps_per_epoch=n, logger_adapter=_metrics_adapter(metrics),
                 show_progress=progress, save_interval=10**9)
        step += n
        wall = wall_before + time.perf_counter() - started
        with open(out / "log.jsonl", "a") as f:
            f.write(json.dumps({"step": step, **metrics, "wall_seconds": round(wall, 1)}) + "\n")
            if tc.eval_every:
                planner = planner_cls(cfg.planner, algo=algo, vocabulary=vocabulary, observe=observe, **extras)
                curve = world.quick_eval(planner, tc.eval_episodes, seed=10_000 + cfg.data.seed, otf=cfg.onthefly)
                f.write(json.dumps({"eval": {"step": step, "wall_seconds": round(wall, 1), **curve}}) + "\n")
                log(f"step {step}: {curve}")
        ckpt.save_with(step, lambda folder: algo.save_model(str(folder / "d3rlpy_state.pt")),
                       {"wall_seconds": round(wall, 1)})
    wall = wall_before + time.perf_counter() - started
    final = save_algorithm(algo, vocabulary, out / "final",
                           meta={"training": {"steps": tc.max_steps, "wall_seconds": round(wall, 1),
                                              "transitions": dataset.transition_count}, **extras})
    log(f"trained {tc.max_steps} steps in {wall / 60:.1f} min -> {final}")
    return final
