"""Replay a recording through perception -> mapping -> the FILM planner slot (open loop).

The agent follows the recorded poses; at every frame the planner answers an action for the map
built so far, which is compared with the recorded expert's action.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters.film.geometry import FILM_CELLS, MapFrame, Pose
from adapters.film.conventions import ACTION_NAMES, pose_to_cell
from adapters.film.planner import FILMPlanner
from adapters.replica.metrics import map_scores, map_statistics, target_recalled
from adapters.replica.pipeline import Pipeline
from adapters.replica.recording import Recording, RecordingError
from adapters.replica.render import explored_box, legend, map_image, panel, snapshot
from mapping import Intrinsics


def pipeline_for(recording: Recording, detector, depth_source, **mapping) -> Pipeline:
    meta = recording.meta
    try:
        frame = MapFrame(**meta["scene"]["map_frame"])
        intrinsics = Intrinsics.from_dict(meta["camera"]["intrinsics"])
        cam = meta["camera"]
        return Pipeline(detector, depth_source, frame, intrinsics, meta["categories"], meta["target"]["type"],
                        float(cam["height_m"]), float(cam["horizon_deg"]), **mapping)
    except (KeyError, TypeError, ValueError) as err:
        raise RecordingError(f"{recording.folder / 'episode.json'}: field {err} is missing or malformed") from None


def episode_info(recording: Recording) -> dict:
    meta = recording.meta
    return {"instruction": meta["instruction"], "task_desc": meta.get("task_desc", ""),
            "categories": meta["categories"], "goal_type": meta["target"]["type"]}


def replay(recording: Recording, detector, depth_source, slot: FILMPlanner, gif: Path | None = None,
           target_min_pixels: int = 20, reference: FILMPlanner | None = None, **mapping) -> dict:
    """One recording's result line: map scores, target recall, action agreement, ms per stage.
    ``reference`` (Fast Marching, when the planner is not) answers on the same maps, so that the
    agreement has a figure beside it."""
    pipe = pipeline_for(recording, detector, depth_source, **mapping)
    slot.reset(episode_info(recording))
    if reference is not None:
        reference.reset(episode_info(recording))
    reference_actions = []
    meta = recording.meta
    scale = float(meta.get("depth_scale", 0.001))
    target, target_inst = meta["target"], meta["target"].get("instance")
    actions, frames, in_view = [], [], False  # frames: (index, rgb, map snapshot, action) until the crop is known
    for fr in recording.frames():
        pose = Pose.from_metres(fr.pose["x"], fr.pose["z"], fr.pose["rotation"])
        inputs = pipe.step(fr.rgb, fr.depth.astype(np.float32) * scale, pose, seg=fr.seg,
                           instance_labels=recording.instance_labels)
        action = ACTION_NAMES[int(slot.plan(inputs))]
        actions.append(action)
        if reference is not None:
            reference_actions.append(ACTION_NAMES[int(reference.plan(inputs))])
        if target_inst is not None:
            in_view |= int((fr.seg == target_inst).sum()) >= target_min_pixels
        if gif is not None:
            plan = slot.plan_obj
            cell, heading = pose_to_cell(inputs["pose_pred"])
            snap = snapshot(pipe.mapper.grid, pipe.categories, target["type"], cell, heading,
                            plan.path_map if plan is not None else None, plan.goal_map if plan is not None else None)
            frames.append((fr.index, fr.rgb, snap, action))
    truth = recording.true_map()
    scores = map_scores(pipe.mapper.grid, pipe.categories, *truth) if truth is not None else {}
    target_cell = pipe.frame.cell_of(target["position"]["x"], target["position"]["z"])
    expert = meta["actions"]
    result = {
        "id": recording.id, "frames": len(recording), **scores,
        "target_in_view": in_view,
        "target_recalled": target_recalled(pipe.mapper.grid, pipe.categories, target["type"], target_cell, FILM_CELLS),
        "action_agreement": float(np.mean([a == b for a, b in zip(actions, expert)])),
        **({"action_agreement_fmm": float(np.mean([a == b for a, b in zip(reference_actions, expert)]))}
           if reference is not None else {}),
        "map_cells": map_statistics(pipe.mapper.grid, pipe.categories),
        "actions": actions, "expert_actions": expert,
        "ms_per_step": {**pipe.ms_per_step(),
                        "planning": round(1000.0 * slot.stats["planning_seconds"] / max(len(actions), 1), 2)},
    }
    if gif is not None and frames:
        write_gif(gif, frames, pipe, recording, result)
        result["gif"] = str(gif)
    return result


def write_gif(gif: Path, frames: list, pipe: Pipeline, recording: Recording, result: dict) -> None:
    """Every frame as camera | map cropped to the episode's explored area, with the legend, the instruction,
    the target, the planner's and the expert's action, and the episode's outcome."""
    import imageio.v3 as iio

    meta = recording.meta
    grid = pipe.mapper.grid
    box = explored_box(grid.obstacle | grid.semantic.any(0), [snap.agent for _, _, snap, _ in frames])
    key = legend(pipe.categories, meta["target"]["type"], pipe.mapper.grid)
    outcome = (f"target {'mapped' if result['target_recalled'] else 'not mapped'}, actions agreeing with the "
               f"expert's: {result['action_agreement']:.0%}")
    images = [panel(rgb, map_image(snap, box), [
        f"instruction: {meta['instruction']}",
        f"target: {meta['target']['type']}   frame {index}: planner {action} / expert {meta['actions'][index]}",
        outcome], key) for index, rgb, snap, action in frames]
    gif.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(gif, np.stack(images), duration=500, loop=0)
