"""Pictures of canvases and plans, in the style of the paper's Figs. 4-7."""

from __future__ import annotations

import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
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
              target: tuple[int, int] | None = None, title: str = "", route: str = "trajectory") -> Path:
    """``plan_figure`` written to ``out`` (PNG)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plan_figure(labels, label_names, path_map=path_map, goal_map=goal_map, trajectory=trajectory,
                      observed=observed, target=target, title=title, route=route)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def plan_figure(labels: np.ndarray, label_names: list[str], *, path_map: np.ndarray | None = None,
                goal_map: np.ndarray | None = None, trajectory: list | None = None,
                observed: np.ndarray | None = None, target: tuple[int, int] | None = None, title: str = "",
                route: str = "trajectory"):
    """Left: the map with ``route`` (``"trajectory"`` walked, or ``"plan"`` painted), a legend of its
    markers and of the labels on it. Middle and right: the painted path and goal channels, with colourbars.
    ``title`` (the instruction and the outcome) is the figure's caption."""
    h, w = labels.shape
    rgb = np.array([[label_colour(label_names[i]) for i in row] for row in labels])
    if observed is not None:
        rgb = np.where(observed[..., None], rgb, 0.55 * rgb + 0.45 * 0.75)
    panels = 1 + (path_map is not None) + (goal_map is not None)
    fig, axes = plt.subplots(1, panels, figsize=(4.6 * panels, 5.4), squeeze=False)
    ax = axes[0, 0]
    ax.imshow(rgb, interpolation="nearest")
    for r in range(h):
        for c in range(w):
            name = label_names[labels[r, c]]
            if name not in BASE_COLOURS:  # above the markers, so that the target's name stays readable
                ax.text(c, r, name[:3], ha="center", va="center", fontsize=6, zorder=5)
    handles = []
    if trajectory:
        t = np.asarray(trajectory)
        handles += ax.plot(t[:, 1], t[:, 0], "-", color="tab:red", lw=2, alpha=0.8, label=route)
        handles += ax.plot(t[0, 1], t[0, 0], "o", color="tab:blue", ms=8, alpha=0.7, ls="", label="agent start")
        handles += ax.plot(t[-1, 1], t[-1, 0], "*", color="tab:red", ms=12, alpha=0.7, ls="", label=f"{route} end")
    if target is not None:
        handles += ax.plot(target[1], target[0], "s", mfc="none", mec="tab:green", ms=13, mew=2.5, ls="",
                           label=f"target ({label_names[labels[target[0], target[1]]]})")
    shown = sorted({label_names[i] for i in np.unique(labels)}, key=lambda n: (n not in BASE_COLOURS, n))
    handles += [Patch(facecolor=label_colour(n), edgecolor="0.4", label=n) for n in shown]
    if observed is not None:
        handles.append(Patch(facecolor=(0.7, 0.7, 0.7), edgecolor="0.4", label="not yet observed (faded)"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=3, fontsize=6,
              frameon=False)
    ax.set_title(f"map + {route}", fontsize=9)
    k = 1
    for name, grid in (("painted path", path_map), ("painted goal", goal_map)):
        if grid is None:
            continue
        image = axes[0, k].imshow(grid, cmap="magma", vmin=0, vmax=1, interpolation="nearest")
        fig.colorbar(image, ax=axes[0, k], fraction=0.046, pad=0.03, label=f"{name.split()[1]} channel (0-1)")
        axes[0, k].set_title(name, fontsize=9)
        k += 1
    for a in axes[0]:
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    return fig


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


def captioned(frame: np.ndarray, lines: list[str], legend: list[tuple[str, tuple[int, int, int]]] = (),
              chars: int | None = None) -> np.ndarray:
    """``frame`` (H, W, 3 uint8) above a white strip: ``legend`` as colour swatches with their names, then
    each of ``lines`` (the instruction, the step, the outcome), cut to the frame's width."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default()
    width = frame.shape[1]
    chars = chars or max(width // 6, 10)
    swatch_rows, x, row = [], 6, 0
    for name, _ in legend:  # lay the swatches out in rows that fit the width
        need = 16 + 6 * len(name) + 10
        if x + need > width and x > 6:
            row, x = row + 1, 6
        swatch_rows.append((row, x))
        x += need
    legend_h = (row + 1) * 16 + 4 if legend else 0
    strip = Image.new("RGB", (width, legend_h + 14 * len(lines) + 6), "white")
    draw = ImageDraw.Draw(strip)
    for (name, colour), (r, x0) in zip(legend, swatch_rows):
        y = 4 + 16 * r
        draw.rectangle([x0, y, x0 + 11, y + 11], fill=tuple(int(c) for c in colour), outline=(90, 90, 90))
        draw.text((x0 + 15, y), name, fill="black", font=font)
    for k, line in enumerate(lines):
        text = line if len(line) <= chars else line[: chars - 3] + "..."
        draw.text((6, legend_h + 3 + 14 * k), text, fill="black", font=font)
    return np.vstack([np.asarray(frame, np.uint8), np.asarray(strip)])
