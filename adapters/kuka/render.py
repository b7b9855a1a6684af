"""A GIF of one Kuka episode: the pybullet camera every ``frame_every`` physics steps, each frame
captioned with the instructions and the count of constraints satisfied at that moment."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.kuka.episodes import KukaEpisode
from adapters.kuka.metric import satisfied
from film_pip.viz import captioned


def episode_gif(world, planner, episode: KukaEpisode, out: str | Path, frame_every: int = 60,
                fps: int = 12) -> tuple[Path, dict]:
    """Play ``episode`` with ``planner`` in ``world`` while filming; returns the GIF and the result line."""
    import imageio.v3 as iio

    scene = world.scene
    total = len(episode.constraints)
    frames: list[np.ndarray] = []

    def caption(image: np.ndarray, outcome: str = "") -> np.ndarray:
        done = satisfied(episode.constraints, scene.block_positions(), scene.held)
        lines = [f"{episode.id} ({episode.task}, {episode.mode})"]
        lines += [f"instruction: {s}" for s in episode.instructions]
        lines.append(f"constraints satisfied: {done} / {total}" + (f"   {outcome}" if outcome else ""))
        return captioned(image, lines)

    scene.film, scene.frame_every = lambda image: frames.append(caption(image)), frame_every
    try:
        task, _ = world.play(planner, episode)
    finally:
        scene.film = None
    result = task.result_line()
    outcome = "success" if result["satisfied"] == result["total"] else "not all satisfied"
    frames += [caption(scene.render(), f"end: {outcome} after {len(task.moves)} moves")] * fps  # hold a second
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out, np.stack(frames), duration=1000 // fps, loop=0)
    return out, result
