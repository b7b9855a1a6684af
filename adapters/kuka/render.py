"""A GIF of one Kuka episode: the pybullet camera every ``frame_every`` physics steps, with the
planner's sentences as the title of the run."""

from __future__ import annotations

from pathlib import Path

from adapters.kuka.episodes import KukaEpisode


def episode_gif(world, planner, episode: KukaEpisode, out: str | Path, frame_every: int = 60,
                fps: int = 12) -> tuple[Path, dict]:
    """Play ``episode`` with ``planner`` in ``world`` while filming; returns the GIF and the result line."""
    import imageio.v3 as iio

    scene = world.scene
    scene.frames, scene.frame_every = [], frame_every
    try:
        task, _ = world.play(planner, episode)
        frames = scene.frames + [scene.render()] * fps  # hold the final scene for a second
    finally:
        scene.frames = None
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out, frames, duration=1000 // fps, loop=0)
    return out, task.result_line()
