"""Pictures that explain themselves: legends, colourbars, the instruction and the outcome on every frame,
the replay map cropped to what was explored, and the Kuka frames' satisfied count."""

from __future__ import annotations

import numpy as np

from film_pip.viz import captioned, plan_figure


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]


def test_a_plan_figure_has_a_legend_colourbars_and_says_plan_on_a_plan():
    names = ["free", "obstacle", "agent", "unknown", "apple", "mug"]
    labels = np.zeros((6, 6), int)
    labels[0, 0], labels[5, 5], labels[2, 3] = 2, 4, 5
    grid = np.zeros((6, 6))
    fig = plan_figure(labels, names, path_map=grid, goal_map=grid, trajectory=[(0, 0), (1, 1), (5, 5)],
                      target=(5, 5), title="go to the apple\nsuccess in 2 steps", route="plan")
    legend = fig.axes[0].get_legend()
    assert legend is not None
    shown = [t.get_text() for t in legend.get_texts()]
    assert {"plan", "agent start", "plan end", "target (apple)", "apple", "mug", "free"} <= set(shown)
    assert "map + plan" in _texts(fig) and "map + trajectory" not in _texts(fig)
    assert {"path channel (0-1)", "goal channel (0-1)"} <= {a.get_ylabel() for a in fig.axes}  # colourbars
    assert any("go to the apple" in t for t in _texts(fig))
    # the target's name is drawn above the markers that sit on it
    marker_z = max(line.get_zorder() for line in fig.axes[0].get_lines())
    assert all(t.get_zorder() > marker_z for t in fig.axes[0].texts if t.get_text() == "app")


def test_a_captioned_frame_carries_its_lines_and_legend():
    frame = np.full((40, 300, 3), 128, np.uint8)
    a = captioned(frame, ["instruction: go to the mug", "frame 3"], [("target", (220, 0, 0))])
    b = captioned(frame, ["instruction: go to the apple", "frame 3"], [("target", (220, 0, 0))])
    assert a.shape[0] > 40 and a.shape[1] == 300 and (a[:40] == frame).all()
    assert (a[40:] != b[40:]).any(), "the caption does not show the instruction"
    assert (a[40:] == (220, 0, 0)).all(-1).sum() >= 50, "the legend swatch is not drawn"
    assert not (captioned(frame, []) [40:] != 255).any()  # no lines, no legend: a blank strip


def test_the_replay_map_is_cropped_to_what_was_mapped():
    from adapters.replica.render import explored_box

    mapped = np.zeros((240, 240), bool)
    mapped[100:130, 60:90] = True
    mapped[2, 230] = True  # one stray depth ray far off
    r0, r1, c0, c1 = explored_box(mapped, [(140, 70)])
    assert r1 - r0 == c1 - c0 < 120, "not cropped"
    assert r0 <= 100 and r1 >= 141 and c0 <= 60 and c1 >= 90, "the mapped area or the agent is cut off"
    assert explored_box(np.zeros((240, 240), bool), []) == (0, 240, 0, 240)


def test_the_kuka_gif_captions_each_frame_with_the_instruction_and_the_satisfied_count(tmp_path):
    import imageio.v3 as iio

    from adapters.kuka.episodes import generate_episode
    from adapters.kuka.render import episode_gif
    from adapters.kuka.world import KukaWorld
    from film_pip.planners.expert import ExpertPlanner

    out, result = episode_gif(KukaWorld(), ExpertPlanner(), generate_episode("rearrange", "single", 0, 2),
                              tmp_path / "ep.gif", frame_every=240)
    frames = iio.imread(out)
    assert result["satisfied"] == result["total"] == 2
    assert frames.shape[1] > 240, "no caption strip under the 240-pixel camera frame"
    caption = frames[:, 240:]
    assert (caption[0] != caption[-1]).any(), "the satisfied count and outcome do not change on the frames"
