"""``film-pip eval ... --workers N`` (a local process pool) and ``--ray ADDRESS`` (a Ray cluster): one
evaluation split into chunks that run side by side and are written as one result file.

- The episodes not yet in the result file are cut, in file order, into chunks of ``eval.batch_size``
  episodes: a chunk is a batch the single process would form too, so a PIP planner, which draws a batch's
  noise together (docs/formats.md, Determinism), plans every episode exactly as one process does.
- Each worker builds the world and the planner once, plays a chunk into a file of its own, and sends the
  lines back; the main process appends them to the result file in chunk order, each line flushed and
  fsynced. So the file holds the lines one process writes, in the same order, timing fields aside. (One
  exception: CompILE batches each canvas size apart, so in a file of mixed sizes a chunk can differ from
  the single process's batches, and PIP's plans with it.)
- A killed run loses at most the chunks in flight (local workers die with the main process); a rerun
  repairs the file and runs what is missing, as a one-process run does.
- The summary is the world's own, from the whole file.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

from film_pip import registry
from film_pip.config import load_config
from film_pip.episode_files import metrics_path, repair_results, set_limits
from film_pip.planners import EvalPlannerError, planner_for_eval


def chunks(ids: list[str], size: int) -> list[list[str]]:
    """``ids`` in order, cut every ``size``."""
    return [ids[i: i + size] for i in range(0, len(ids), max(1, size))]


class ShardPlayer:
    """One worker: the world and planner built once, then chunks played on demand."""

    def __init__(self, config: str, overrides: list[str], episodes_file: str, threads: int | None = None):
        import torch

        if threads:
            torch.set_num_threads(threads)
        self.cfg = load_config(config, overrides)
        set_limits(**self.cfg.limits.model_dump())
        self.world = registry.worlds.get(self.cfg.world.type)(self.cfg.world)
        self.planner = planner_for_eval(self.cfg)
        self.episodes_file = episodes_file
        self._episodes: dict[str, Any] | None = None

    def episodes(self) -> dict[str, Any]:
        if self._episodes is None:
            self._episodes = {}
            for item in self.world.read(self.episodes_file):
                if not isinstance(item, Exception):
                    self._episodes.setdefault(item.id, item)
        return self._episodes

    def play(self, ids: list[str], viz_dir: str | None = None) -> list[tuple[str, str]]:
        """(result line, metrics line) of each episode of the chunk that played (a skipped one has none)."""
        episodes = self.episodes()
        with tempfile.TemporaryDirectory(prefix="film-pip-shard-") as tmp:
            out = Path(tmp) / "chunk.jsonl"
            options = {"batch_size": self.cfg.eval.batch_size}
            if viz_dir:
                options["viz_dir"] = viz_dir
            self.world.evaluate(self.planner, [episodes[i] for i in ids], self.cfg.onthefly, output=out,
                                progress=False, log=lambda m: print(m, file=sys.stderr), **options)
            results = out.read_text(encoding="utf-8").splitlines() if out.is_file() else []
            side = metrics_path(out)
            metrics = side.read_text(encoding="utf-8").splitlines() if side.is_file() else [""] * len(results)
        return list(zip(results, metrics))


_PLAYER: ShardPlayer | None = None


def _die_with_parent() -> None:
    """A pool worker must not outlive a killed evaluation and write on (Linux; elsewhere best effort)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _start_worker(config: str, overrides: list[str], episodes_file: str, threads: int) -> None:
    global _PLAYER
    _die_with_parent()
    _PLAYER = ShardPlayer(config, overrides, episodes_file, threads)


def _play_chunk(job: tuple[list[str], str | None]) -> list[tuple[str, str]]:
    assert _PLAYER is not None
    return _PLAYER.play(*job)


def _local_results(config: str, overrides: list[str], episodes_file: str, jobs: list, workers: int
                   ) -> Iterator[list[tuple[str, str]]]:
    import multiprocessing as mp

    threads = max(1, (os.cpu_count() or 1) // workers)
    ctx = mp.get_context("spawn")  # torch and fork do not mix
    with ctx.Pool(workers, initializer=_start_worker, initargs=(config, overrides, episodes_file, threads)) as pool:
        yield from pool.imap(_play_chunk, jobs)  # in chunk order, whichever worker finishes first


def _ray_results(address: str, config: str, overrides: list[str], episodes_file: str, jobs: list, workers: int
                 ) -> Iterator[list[tuple[str, str]]]:
    try:
        import ray
    except ImportError:
        raise EvalPlannerError("--ray needs the ray extra: pip install -e \".[ray]\"") from None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=None if address == "local" else address, include_dashboard=False,
                 log_to_driver=False)
    try:
        actor = ray.remote(ShardPlayer)
        players = [actor.remote(config, overrides, episodes_file, 1) for _ in range(workers)]
        pending = [players[k % workers].play.remote(*job) for k, job in enumerate(jobs)]
        for ref in pending:  # in chunk order
            yield ray.get(ref)
    finally:
        if started_here:
            ray.shutdown()


def evaluate_sharded(config: str, overrides: list[str], episodes_file: str, output: str | Path, workers: int,
                     ray_address: str | None = None, viz_dir: str | None = None, progress: bool = True,
                     log: Callable[[str], None] | None = None, planner=None) -> dict:
    """Play the episodes of ``episodes_file`` not yet in ``output`` in ``workers`` processes (local, or Ray
    actors at ``ray_address``; ``local`` starts a Ray instance on this machine), write them to ``output``
    in file order, and return the world's summary of the whole file (``planner``: the config's, if built
    already; it plays nothing here)."""
    from tqdm.auto import tqdm

    log = log or (lambda m: print(m, file=sys.stderr))
    cfg = load_config(config, overrides)
    world = registry.worlds.get(cfg.world.type)(cfg.world)
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = repair_results(out, log)
    if done:
        log(f"resuming: {len(done)} episodes already in {out}")
    ids = list(dict.fromkeys(item.id for item in world.read(episodes_file) if not isinstance(item, Exception)))
    pending = [i for i in ids if i not in done]
    jobs = [(chunk, viz_dir) for chunk in chunks(pending, cfg.eval.batch_size)]
    if jobs:
        source = (_ray_results(ray_address, config, overrides, episodes_file, jobs, workers) if ray_address
                  else _local_results(config, overrides, episodes_file, jobs, workers))
        bar = tqdm(total=len(pending), desc=f"episodes ({workers} workers)", disable=not progress,
                   dynamic_ncols=True)
        with open(out, "a", encoding="utf-8") as res_f, open(metrics_path(out), "a", encoding="utf-8") as side_f:
            for (chunk, _), lines in zip(jobs, source):
                for result, metrics in lines:
                    for f, line in ((res_f, result), (side_f, metrics)):
                        f.write(line + "\n")
                        f.flush()
                        os.fsync(f.fileno())
                bar.update(len(chunk))
        bar.close()
    # every episode is in the file now: the world's own evaluation plays nothing and writes its summary
    return world.evaluate(planner or planner_for_eval(cfg), world.read(episodes_file), cfg.onthefly,
                          batch_size=cfg.eval.batch_size, output=out, progress=False, log=log)
