"""ALFRED navigation episodes (docs/worlds.md, format 1): built from trajectories, read per line.

One episode per GotoLocation subgoal and annotation. Its expert actions are that subgoal's moves
(MoveAhead, RotateLeft, RotateRight); its Look* actions do not change the pose on the map and are
left out.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from adapters.alfred.data import AlfredDataError, ObjectId, Trajectory
from adapters.film.geometry import MOVES, Pose, integrate
from film_pip.episode_files import EpisodeError, check_instruction, parse_line, read_lines

FORMAT = 1
MAX_STEPS = 100


class PoseSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    x: float
    z: float
    rotation: Literal[0, 90, 180, 270]


class Position(BaseModel):
    model_config = ConfigDict(extra="forbid")
    x: float
    y: float
    z: float


class TargetSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    type: str = Field(min_length=1)
    object_id: str = Field(min_length=1)
    position: Position


class AlfredEpisode(BaseModel):
    model_config = ConfigDict(extra="forbid")

    format: Literal[1]
    id: str = Field(min_length=1)
    split: str
    floor_plan: str
    ann: int = Field(ge=0)
    subgoal: int = Field(ge=0)
    start: PoseSpec
    instruction: str
    instruction_within_limits = field_validator("instruction")(check_instruction)
    task_desc: str = ""
    next_instruction: str = ""
    next_within_limits = field_validator("next_instruction")(check_instruction)
    target: TargetSpec
    expert_actions: list[Literal["MoveAhead", "RotateLeft", "RotateRight"]]
    max_steps: int = Field(MAX_STEPS, ge=1)

    @field_validator("expert_actions", mode="before")
    @classmethod
    def _drop_look(cls, actions):
        """ALFRED's own sequences hold LookUp / LookDown: they move nothing on the map, so they neither
        fail the line nor count towards the expert's path length."""
        return [a for a in actions if a not in ("LookUp", "LookDown")] if isinstance(actions, list) else actions

    @property
    def trajectory_key(self) -> str:
        return self.id.rsplit("/", 2)[0]

    @property
    def start_pose(self) -> Pose:
        return Pose.from_metres(self.start.x, self.start.z, self.start.rotation)


def subgoal_target(traj: Trajectory, i: int) -> ObjectId:
    """The object the interaction after GotoLocation ``i`` acts on (PutObject: the receptacle)."""
    if i + 1 >= len(traj.high_pddl):
        raise AlfredDataError(f"{traj.path}: field 'plan.high_pddl[{i + 1}]' is missing after a GotoLocation")
    action = traj.high_pddl[i + 1].get("planner_action", {})
    key = "receptacleObjectId" if action.get("action") == "PutObject" else "objectId"
    raw = action.get(key)
    if not isinstance(raw, str):
        raise AlfredDataError(f"{traj.path}: field 'plan.high_pddl[{i + 1}].planner_action.{key}' is missing")
    try:
        return ObjectId.parse(raw)
    except ValueError as err:
        raise AlfredDataError(f"{traj.path}: field 'plan.high_pddl[{i + 1}].planner_action.{key}': {err}") from None


def expert_poses(traj: Trajectory) -> list[Pose]:
    """Every pose the expert occupies, integrating all low actions from ``scene.init_action``."""
    return integrate(Pose.from_metres(*traj.init), [a.action for a in traj.low_actions])


def build_episodes(traj: Trajectory) -> Iterator[AlfredEpisode | EpisodeError]:
    poses = expert_poses(traj)
    for k, high in enumerate(traj.high_pddl):
        if high.get("discrete_action", {}).get("action") != "GotoLocation":
            continue
        i = int(high.get("high_idx", k))
        try:
            target = subgoal_target(traj, k)
        except AlfredDataError as err:
            yield EpisodeError(str(err))
            continue
        before = sum(1 for a in traj.low_actions if a.high_idx < i)
        start = poses[before]
        moves = [a.action for a in traj.low_actions if a.high_idx == i and a.action in MOVES]
        for n, ann in enumerate(traj.annotations):
            if i >= len(ann.high_descs):
                yield EpisodeError(f"{traj.path}: field 'turk_annotations.anns[{n}].high_descs[{i}]' is missing")
                continue
            yield AlfredEpisode(
                format=FORMAT, id=f"{traj.key}/{n}/{i}", split=traj.split, floor_plan=traj.floor_plan,
                ann=n, subgoal=i, start=PoseSpec(**start.as_dict()),
                instruction=ann.high_descs[i].strip(), task_desc=ann.task_desc.strip(),
                next_instruction=ann.high_descs[i + 1].strip() if i + 1 < len(ann.high_descs) else "",
                target=TargetSpec(type=target.type, object_id=target.raw,
                                  position=Position(x=target.x, y=target.y, z=target.z)),
                expert_actions=moves, max_steps=MAX_STEPS,
            )


def episode_line(ep: AlfredEpisode) -> str:
    return json.dumps(ep.model_dump(mode="json"))


def parse_episode(line: str, lineno: int = 0) -> AlfredEpisode:
    return parse_line(AlfredEpisode, line, lineno)


def read_episodes(path: str | Path) -> Iterator[AlfredEpisode | EpisodeError]:
    return read_lines(AlfredEpisode, path)


def write_episodes(items: Iterable[AlfredEpisode | EpisodeError], out, log=print) -> int:
    n = 0
    for item in items:
        if isinstance(item, EpisodeError):
            log(f"skipped: {item}")
        else:
            out.write(episode_line(item) + "\n")
            n += 1
    return n
