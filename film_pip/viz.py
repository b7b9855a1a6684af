"""Pictures of canvases and plans, in the style of the paper's Figs. 4-7."""

from __future__ import annotations

import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from film_pip.types import AGENT, FREE, OBSTACLE, UNKNOWN, VISITED  # noqa: E402

BASE_COLOURS = {FREE: (1.0, 1.0, 1.0), OBSTACLE: (0.15, 0.15, 0.15), AGENT: (0.2, 0.4, 1.0),
                UNKNOWN: (0.75, 0.75, 0.75), VISITED: (0.8, 0.88, 1.0)}


def label_colour(name: str) -> tuple[float, float, float]:
    if name in BASE_COLOURS:
        return BASE_COLOURS[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # the same colour in every process
    return tuple(0.35 + 0.6 * rng.random(3))  # type: ignore[return-value]


def draw_plan(labels: np.ndarray, label_names: list[str], out: str | Path, *,
              path_map: np.ndarray | None = None, goal_map: np.ndarray | None = None,
              trajectory: list | None = None, observed: np.ndarray | None = None,
              target: tuple[int, int] | None = None, title: str = "") -> Path:
    """Left: the map with the trajectory. Middle and right: the painted path and goal channels."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    h, w = labels.shape
    rgb = np.array([[label_colour(label_names[i]) for i in row] for row in labels])
    if observed is not None:
        rgb = np.where(observed[..., None], rgb, 0.55 * rgb + 0.45 * 0.75)
    panels = 1 + (path_map is not None) + (goal_map is not None)
    fig, axes = plt.subplots(1, panels, figsize=(4 * panels, 4.4), squeeze=False)
    ax = axes[0, 0]
    ax.imshow(rgb, interpolation="nearest")
    for r in range(h):
        for c in range(w):
            name = label_names[labels[r, c]]
            if name not in BASE_COLOURS:
                ax.text(c, r, name[:3], ha="center", va="center", fontsize=6)
    if trajectory:
        t = np.asarray(trajectory)
        ax.plot(t[:, 1], t[:, 0], "-", color="tab:red", lw=2)
        ax.plot(t[0, 1], t[0, 0], "o", color="tab:blue", ms=8)
        ax.plot(t[-1, 1], t[-1, 0], "*", color="tab:red", ms=12)
    if target is not None:
        ax.plot(target[1], target[0], "s", mfc="none", mec="tab:green", ms=13, mew=2.5)
    ax.set_title("map + trajectory (target boxed)" if target is not None else "map + trajectory", fontsize=9)
    k = 1
    for name, grid in (("painted path", path_map), ("painted goal", goal_map)):
        if grid is None:
            continue
        axes[0, k].imshow(grid, cmap="magma", vmin=0, vmax=1, interpolation="nearest")
        axes[0, k].set_title(name, fontsize=9)
        k += 1
    for a in axes[0]:
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def episode_gif(labels: np.ndarray, label_names: list[str], trajectory: list, out: str | Path, *,
                observed_per_step: list[np.ndarray] | None = None, target: tuple[int, int] | None = None,
                title: str = "", fps: int = 4) -> Path:
    """An animated GIF of an episode: the trajectory growing one move per frame."""
    import imageio.v3 as iio

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    frames = []
    tmp = out.with_suffix(".frame.png")
    for k in range(1, len(trajectory) + 1):
        obs = observed_per_step[k - 1] if observed_per_step else None
        draw_plan(labels, label_names, tmp, trajectory=trajectory[:k], observed=obs, target=target,
                  title=f"{title}\nstep {k - 1}")
        frames.append(iio.imread(tmp))
    tmp.unlink(missing_ok=True)
    iio.imwrite(out, np.stack(frames), duration=1000 // fps, loop=0)
    return out
