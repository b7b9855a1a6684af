"""The ALFRED adapter on real ALFRED data (the full set, or the slice in tests/data/alfred): reader,\nepisodes, world rules."""

import json
from pathlib import Path

import numpy as np
import pytest

from adapters.alfred.data import AlfredDataError, ObjectId, default_root, iter_trajectories, load_trajectory
from adapters.alfred.episodes import build_episodes, episode_line, expert_poses, parse_episode, EpisodeError
from adapters.film.geometry import MapFrame, Pose, integrate
from adapters.alfred.scene import SceneMap
from adapters.alfred.visibility import CameraView, visible_cells
from tests.conftest import needs_full_alfred

ROOT = default_root()  # the full data, or the slice in tests/data/alfred (tests/conftest.py)
FULL = sorted((ROOT / "full_samples").glob("*/*/*/traj_data.json"))


def test_reader_reads_full_and_stripped_files_alike():
    full = load_trajectory(FULL[-1])
    stripped = load_trajectory(ROOT / "json_2.1.0" / full.split / full.task / full.trial / "traj_data.json")
    assert full.split == "valid_unseen" and full.floor_plan == stripped.floor_plan == "FloorPlan308"
    assert full.low_actions == stripped.low_actions and full.init == stripped.init
    assert [a.high_descs for a in full.annotations] == [a.high_descs for a in stripped.annotations]
    assert ObjectId.parse("AlarmClock|-00.82|+00.86|-01.36").z == pytest.approx(-1.36)


def test_bad_file_names_the_file_and_the_field(tmp_path):
    data = json.loads(FULL[0].read_text())
    del data["scene"]["init_action"]["rotation"]
    bad = tmp_path / "valid_seen" / "task" / "trial" / "traj_data.json"
    bad.parent.mkdir(parents=True)
    bad.write_text(json.dumps(data))
    with pytest.raises(AlfredDataError, match=r"traj_data.json: field 'scene.init_action.rotation' is missing"):
        load_trajectory(bad)
    bad.write_text("{")
    with pytest.raises(AlfredDataError, match="cannot read"):
        load_trajectory(bad)


def test_episodes_follow_the_design_rules():
    traj = load_trajectory(FULL[-1])
    eps = [e for e in build_episodes(traj) if not isinstance(e, EpisodeError)]
    assert len(eps) == 2 * len(traj.annotations)  # two GotoLocation subgoals, one episode per annotation
    second = next(e for e in eps if e.subgoal == 2 and e.ann == 0)
    before = sum(1 for a in traj.low_actions if a.high_idx < 2)
    assert second.start_pose == expert_poses(traj)[before]
    assert second.instruction == traj.annotations[0].high_descs[2]
    assert second.target.type == "DeskLamp"  # the ToggleObject after it acts on the lamp
    assert set(second.expert_actions) <= {"MoveAhead", "RotateLeft", "RotateRight"}
    assert parse_episode(episode_line(second)) == second
    assert second.next_instruction == traj.annotations[0].high_descs[3]  # the step the walk leads to


def test_the_next_steps_description_reaches_the_planner_only_where_the_world_asks():
    from adapters.alfred.play import episode_info
    from adapters.alfred.training import instruction_text
    from adapters.film.planner import instruction_of

    traj = load_trajectory(FULL[-1])
    ep = next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError) and e.subgoal == 0)
    assert ep.next_instruction and ep.next_instruction not in ep.instruction
    plain, told = instruction_of(episode_info(ep, [])), instruction_of(episode_info(ep, [], read_next=True))
    assert ep.next_instruction not in plain and plain == instruction_text(ep)
    assert episode_info(ep, [])["next_step"] == ep.next_instruction  # the slot's instance grounding reads it
    assert told == f"{ep.instruction} {ep.next_instruction} {ep.task_desc}" == instruction_text(ep, True)
    old = json.loads(episode_line(ep))
    del old["next_instruction"]  # episode files written before the field read as before
    assert parse_episode(json.dumps(old)).next_instruction == ""


def test_malformed_episode_line_names_line_and_field():
    traj = load_trajectory(FULL[-1])
    ep = next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError))
    data = json.loads(episode_line(ep))
    data["start"]["rotation"] = 45
    with pytest.raises(EpisodeError, match=r"line 7 .*field 'start.rotation'"):
        parse_episode(json.dumps(data), 7)


def test_poses_and_moves():
    p = Pose.from_metres(0.5, -1.0, 0)
    assert p.ahead().as_dict() == {"x": 0.5, "z": -0.75, "rotation": 0}
    assert p.turned("RotateRight").rotation == 90 and p.turned("RotateLeft").rotation == 270
    assert Pose(0, 0, 90).ahead() == Pose(1, 0, 90)
    assert integrate(p, ["LookDown", "MoveAhead", "PickupObject"])[-1] == p.ahead()
    frame = MapFrame(r0=24, c0=-24)
    # FILM's frame: +x is -row, +z is +col, and o = -rotation
    assert frame.cell(1, 0)[0] == frame.cell(0, 0)[0] - 1 and frame.cell(0, 1)[1] == frame.cell(0, 0)[1] + 1
    assert frame.film_o(90) == 270 and frame.rotation_of(270) == 90


def test_visibility_has_a_field_of_view_a_range_and_occlusion():
    free = np.ones((48, 48), bool)
    free[20, 26:] = False  # a wall across the row 20, right of the agent
    seen = visible_cells(free, (24, 24), film_o=0.0)  # facing +col
    assert seen[24, 30] and not seen[24, 18]  # ahead yes, behind no
    assert not seen[24, 24 + 21]  # beyond 5 m
    assert not seen[10, 24]  # 90 degrees off the heading
    seen_up = visible_cells(free, (24, 30), film_o=270.0, see_into_m=0.0)  # facing -row, at the wall's column
    assert seen_up[20, 30] and not seen_up[17, 30]  # the wall is seen, what is behind it is not
    assert visible_cells(free, (24, 30), film_o=270.0)[17, 30]  # a one-cell counter is seen over


def test_furniture_is_seen_into_and_deep_non_free_space_occludes():
    free = np.ones((48, 48), bool)
    free[18:, :] = False  # a counter from row 18 on, then the rest of the house
    seen = visible_cells(free, (16, 20), film_o=90.0)  # facing +row, towards the counter
    assert seen[18, 20] and seen[20, 20] and seen[22, 20]  # a sink 3 cells into the counter is seen
    assert not seen[25, 20]  # 2 m into non-free space is not


def _island_scene() -> SceneMap:
    """Open floor with a counter island (rows 20-21, columns 15-25) holding a mug on top and a CD
    inside, and a wall (rows 34+) that nothing touches."""
    free = np.ones((48, 48), bool)
    free[20:22, 15:26] = False
    free[34:, :] = False
    frame = MapFrame(0, 0, 48)
    place = lambda r, c, y: (-r * 0.25, y, c * 0.25)  # noqa: E731  (x, y, z) of a cell's centre
    positions = {("CounterTop", (20, 17)): place(20, 17, 0.9), ("Mug", (20, 20)): place(20, 20, 0.95),
                 ("CD", (21, 23)): place(21, 23, 0.2)}
    return SceneMap(frame, free, list(positions), {}, positions)


def test_camera_view_sees_over_counters_not_through_walls():
    scene = _island_scene()
    s = scene.surfaces()
    assert s.furniture[20, 20] and s.height[20, 20] < 0.9 and s.height[20, 17] == 0.9  # under the mug; counter
    assert s.height[34, 20] == 2.5 and s.height[10, 10] == 0.0
    seen, objects = CameraView().look(scene, (16, 20), film_o=90.0)  # facing +row, towards the island
    assert seen[20, 20] and ("Mug", (20, 20)) in objects  # the counter top and the mug on it
    assert ("CD", (21, 23)) not in objects  # inside the counter
    assert not seen[22, 20] and seen[30, 20]  # the floor just behind the counter is hidden, the room beyond is not
    assert not seen[17, 20] and not seen[16, 20] and not seen[12, 20]  # under the image, the own cell, behind
    assert not seen[36, 20]  # behind the wall
    seen_wall, _ = CameraView().look(scene, (30, 20), film_o=90.0)
    assert seen_wall[34, 20] and not seen_wall[40, 20]


def test_a_counters_front_and_a_lamps_clearance_do_not_hide_what_stands_behind_them():
    free = np.ones((48, 48), bool)
    free[18:, :] = False  # the agent is kept off the counter, which runs from row 18 into the walls
    place = lambda r, c, y: (-r * 0.25, y, c * 0.25)  # noqa: E731
    positions = {("Sink", (20, 20)): place(20, 20, 0.93),  # two cells into the counter, nothing in front
                 ("FloorLamp", (20, 35)): place(20, 35, 0.0)}  # stands on the floor, in its own clearance
    scene = SceneMap(MapFrame(0, 0, 48), free, list(positions), {}, positions)
    s = scene.surfaces()
    assert s.furniture[18, 20] and s.height[18, 20] == 0.9  # the counter's front, not a wall
    assert s.height[18, 10] == 2.5  # no object behind it: a wall
    assert s.height[20, 35] == 0.0 and s.height[18, 35] == 0.0 and s.object_tops["FloorLamp", (20, 35)] == 1.5
    _, objects = CameraView().look(scene, (16, 20), film_o=90.0)
    assert ("Sink", (20, 20)) in objects
    _, objects = CameraView().look(scene, (15, 33), film_o=90.0)
    assert ("FloorLamp", (20, 35)) in objects
    sink = {("Sink", (20, 20)): positions["Sink", (20, 20)]}
    old = SceneMap(MapFrame(0, 0, 48), free, list(sink), {}, sink)
    walled = old.surfaces()
    walled.height[18, 20] = 2.5  # the front drawn as a wall hides the sink
    assert ("Sink", (20, 20)) not in CameraView().visible_objects(old, walled, (16, 20), 90.0)


def test_camera_view_keeps_to_the_tilted_image():
    free = np.ones((48, 48), bool)
    seen = CameraView().visible_cells(SceneMap(MapFrame(0, 0, 48), free).surfaces(), (24, 10), film_o=0.0)
    # a camera tilted 45 degrees down spans about +-60 degrees of the floor at its bottom edge, +-27 at
    # its top: 34 degrees off the heading is in view at 0.9 m and out of it at 4.5 m
    assert seen[22, 13] and not seen[14, 25]
    assert not seen[24, 10 + 25]  # beyond 5 m of depth


def test_expert_replay_meets_the_success_rule_in_the_world():
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig

    world = AlfredNavWorld(AlfredNavWorldConfig(observability="full"))
    traj = next(t for t in iter_trajectories("valid_seen", limit=3) if not isinstance(t, AlfredDataError))
    from film_pip.planners.expert import ExpertPlanner

    results = [world.play(ExpertPlanner(), ep)[0] for ep in build_episodes(traj) if not isinstance(ep, EpisodeError)]
    assert results and all(t.success and t.collisions == 0 for t in results)
    task = world.make_task(next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError)))
    for _ in range(60):  # walking straight must hit a wall within 15 m: a collision, the agent stays
        before = task.pose
        task.step("MoveAhead")
        if task.collisions:
            assert task.pose == before
            break
    assert task.collisions == 1


def test_pip_trains_on_alfred_states_and_plans_through_the_film_slot(tmp_path):
    """A tiny PIP trained two steps on real train-split states, then played through the FILM slot."""
    from adapters.alfred.world import AlfredNavWorld
    from film_pip.config import load_config
    from film_pip.planners.pip import PIPConfig, PIPPlanner
    from film_pip.training import train
    from tests.conftest import TINY_MODEL

    cfg = load_config(raw={
        "world": {"type": "alfred_nav", "goal_at": "object"}, "planner": {"type": "film_fmm"},
        "text_encoder": {"type": "onehot"},
        "model": dict(TINY_MODEL), "data": {"episodes": 6, "seed": 3, "states_per_episode": 2},
        "train": {"output_dir": str(tmp_path / "run"), "max_steps": 2, "batch_size": 4, "warmup_steps": 1}})
    final = train(cfg, progress=False, log=lambda _: None)
    world = AlfredNavWorld()
    traj = next(t for t in iter_trajectories("valid_unseen", limit=2) if not isinstance(t, AlfredDataError))
    eps = [e for e in build_episodes(traj) if not isinstance(e, EpisodeError)][:2]
    for ep in eps:
        ep.max_steps = 8
    planner = PIPPlanner(PIPConfig(checkpoint=str(final), num_inference_steps=2))
    assert not planner.goal_marks_stand  # read from the checkpoint: the goal channel marks the object
    summary = world.evaluate(planner, eps,
                             output=tmp_path / "res.jsonl", progress=False, log=lambda _: None)
    lines = [json.loads(l) for l in (tmp_path / "res.jsonl").read_text().splitlines()]
    assert summary["episodes"] == 2 and summary["collisions"] == 0  # psi never moves into a known obstacle
    assert all(len(r["poses"]) == len(r["actions"]) + 1 for r in lines)
    assert summary["replans_mean"] >= 1


def test_training_states_mix_full_and_partial_observability():
    from adapters.alfred.training import training_set
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig

    data = DataConfig(episodes=4, seed=3, states_per_episode=2)
    unknown = lambda ds: [bool((ds.labels[i] == ds.vocabulary.index("unknown")).any()) for i in range(len(ds))]  # noqa: E731
    partial = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=0.0)), data, progress=False)
    full = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0)), data, progress=False)
    assert all(unknown(partial)) and not any(unknown(full))
    assert (full.path.sum((1, 2)) > 0).all() and np.isclose(full.goal.max((1, 2)), 1.0).all()


def test_training_states_read_the_next_step_where_the_world_asks():
    from adapters.alfred.training import training_set, train_episodes
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig

    data = DataConfig(episodes=3, seed=3, states_per_episode=1)
    world = AlfredNavWorld(AlfredNavWorldConfig(next_step_instruction=True))
    nexts = [ep.next_instruction for ep, _ in train_episodes(world, data, print)]
    told = training_set(world, data, progress=False).instructions
    plain = training_set(AlfredNavWorld(AlfredNavWorldConfig()), data, progress=False).instructions
    assert all(any(n in t for t in told) for n in nexts)
    assert not any(n in t for n in nexts for t in plain)


def test_goal_channel_marks_the_stop_cell_or_the_target_object():
    from adapters.alfred.training import training_set
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig

    data = DataConfig(episodes=4, seed=3, states_per_episode=2)
    peaks = lambda ds: [np.unravel_index(int(np.argmax(g)), g.shape) for g in ds.goal]  # noqa: E731
    stand = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0)), data, progress=False)
    assert all(stand.path[i][p] == 1 for i, p in enumerate(peaks(stand)))  # the end of the expert's path
    obj = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0, goal_at="object")), data,
                       progress=False)
    specials = {stand.vocabulary.index(n) for n in ("free", "obstacle", "unknown")}
    assert all(int(obj.labels[i][p]) not in specials for i, p in enumerate(peaks(obj)))  # an object's cell


def test_objects_sit_at_their_5cm_pixel_inside_their_25cm_cell():
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from adapters.film.planner import canvas_request, pool_max

    frame = MapFrame(r0=10, c0=-10)
    assert frame.sub_cell(0.0, 0.0) == (2, 2)  # a cell's centre
    assert frame.sub_cell(0.1, -0.1) == (0, 0)  # +x is up the rows, -z is down the columns
    world = AlfredNavWorld(AlfredNavWorldConfig(observability="full"))
    traj = next(t for t in iter_trajectories("valid_seen", limit=1) if not isinstance(t, AlfredDataError))
    task = world.make_task(next(e for e in build_episodes(traj) if not isinstance(e, EpisodeError)))
    categories = task.scene.object_types()
    inputs = task.planner_inputs(categories)
    sem = inputs["sem_map_pred"]
    for kind, cell in task.scene.objects:
        block = sem[categories.index(kind), cell[0] * 5:cell[0] * 5 + 5, cell[1] * 5:cell[1] * 5 + 5]
        sr, sc = task.scene.sub_cells[(kind, cell)]
        assert block[sr, sc] == 1.0 and 4 <= block.sum() <= 9
    # pooled to the canvas, every object is in exactly its own cell
    for k, kind in enumerate(categories):
        cells = {c for t, c in task.scene.objects if t == kind}
        assert {tuple(map(int, rc)) for rc in zip(*np.nonzero(pool_max(sem[k], 5) >= 0.5))} == cells
    assert canvas_request(inputs, categories, "x").labels.shape == (48, 48)
    # the canvas the world hands over is the one the slot would pool back from the 5 cm maps
    for observability in ("full", "partial"):
        task = AlfredNavWorld(AlfredNavWorldConfig(observability=observability)).make_task(task.episode)
        for action in ["RotateLeft", "MoveAhead", "MoveAhead", "RotateRight", "MoveAhead"]:
            task.step(action)
        inputs = task.planner_inputs(categories)
        handed = canvas_request(inputs, categories, "x")
        pooled = canvas_request({k: v for k, v in inputs.items() if k != "canvas"}, categories, "x")
        assert np.array_equal(handed.labels, pooled.labels) and np.array_equal(handed.passable, pooled.passable)
        assert np.array_equal(handed.observed, pooled.observed) and handed.label_names == pooled.label_names
        assert len(set(handed.labels.ravel().tolist())) > 3  # objects, obstacles, free and unknown all there


def test_turned_frames_bring_the_heading_up_and_keep_samples_whole():
    from adapters.alfred.training import training_set
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig
    from film_pip.grid import turns_to_face_up

    for heading, ahead in ((0, (5, 6)), (90, (6, 5)), (180, (5, 4)), (270, (4, 5))):  # FILM: 0 = +col, 90 = +row
        grid = np.zeros((11, 11), int)
        grid[5, 5], grid[ahead] = 1, 2
        turned = np.rot90(grid, turns_to_face_up(heading))
        assert turned[5, 5] == 1 and turned[4, 5] == 2, heading

    data = DataConfig(episodes=4, seed=3, states_per_episode=2)
    base = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0)), data, progress=False)
    ego = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0, canvas_frame="agent")), data,
                       progress=False)
    instr = training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0, canvas_frame="instruction")),
                         data, progress=False)
    turns = {"agent": [], "instruction": []}
    for name, ds in (("agent", ego), ("instruction", instr)):
        for i in range(len(base)):
            k = next(k for k in range(4) if np.array_equal(np.rot90(base.labels[i], k), ds.labels[i]))
            assert np.array_equal(np.rot90(base.path[i], k), ds.path[i])
            assert np.array_equal(np.rot90(base.goal[i], k), ds.goal[i])
            turns[name].append(k)
    assert len(set(turns["agent"])) > 1
    # a state after the expert turned: the agent's frame turned with it, the instruction's did not
    assert turns["agent"] != turns["instruction"]


@needs_full_alfred
def test_holdout_floor_plans_stay_out_of_training_and_feed_quick_eval():
    from adapters.alfred.data import floor_plan_of, trajectory_files
    from adapters.alfred.training import train_episodes
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig

    files = trajectory_files("train")
    plans = sorted({floor_plan_of(f) for f in files[:400]})[:2]
    world = AlfredNavWorld(AlfredNavWorldConfig(holdout_floor_plans=plans))
    seen = {ep.floor_plan for ep, _ in train_episodes(world, DataConfig(episodes=300, seed=3), print)}
    assert seen and not seen & set(plans)
    assert floor_plan_of(files[0]) == load_trajectory(files[0]).floor_plan
    with pytest.raises(ValueError, match="holdout_floor_plans"):
        AlfredNavWorldConfig(eval_split="holdout")


def test_an_arrival_radius_past_the_success_radius_is_a_config_error_naming_the_field():
    from film_pip.config import ConfigError, load_config

    config = Path(__file__).resolve().parent.parent / "configs" / "alfred-nav-pip.yaml"
    assert load_config(config, ["world.arrival.hedge_reach_m=1.5"]).world.arrival.hedge_reach_m == 1.5
    with pytest.raises(ConfigError, match="world.arrival.hedge_reach_m=1.75"):
        load_config(config, ["world.arrival.hedge_reach_m=1.75"])
    with pytest.raises(ConfigError, match="world.arrival.reach_m"):
        load_config(config, ["world.arrival.reach_m=2"])


@pytest.mark.parametrize("config, frame", [("alfred-nav-pip.yaml", "map"),
                                           ("alfred-nav-pip-instruction.yaml", "instruction")])
def test_shipped_alfred_checkpoints_play_unseen_episodes_without_collisions(tmp_path, config, frame):
    from adapters.alfred.world import AlfredNavWorld
    from film_pip.config import load_config
    from film_pip.planners import build_planner

    cfg = load_config(Path(__file__).resolve().parent.parent / "configs" / config)
    planner = build_planner(cfg.planner)
    assert planner.canvas_frame == frame  # read from the checkpoint, as it was trained
    world = AlfredNavWorld(cfg.world)
    traj = next(t for t in iter_trajectories("valid_unseen", limit=2) if not isinstance(t, AlfredDataError))
    eps = [e for e in build_episodes(traj) if not isinstance(e, EpisodeError)][:2]
    summary = world.evaluate(planner, eps, output=tmp_path / "res.jsonl", progress=False, log=lambda _: None)
    assert summary["episodes"] == 2 and summary["collisions"] == 0


def test_the_success_rule_fails_a_stop_too_far_or_facing_away():
    """ALFRED's rule: Stop within 1.5 m of the target, facing it within 45 degrees. Stops just inside,
    just outside, and close but facing away, each played through the task's own Stop."""
    from adapters.alfred.task import SUCCESS_RADIUS_M
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from adapters.film.geometry import Pose, heading_error

    world = AlfredNavWorld(AlfredNavWorldConfig(observability="full"))
    episode = world.example_episodes(1)[0]
    t = episode.target.position
    poses = [Pose(int(round(t.x / 0.25)) + dx, int(round(t.z / 0.25)) + dz, rot)
             for dx in range(-9, 10) for dz in range(-9, 10) for rot in (0, 90, 180, 270)]

    def dist(p):
        return float(np.hypot(p.x - t.x, p.z - t.z))

    inside = next(p for p in poses if 1.25 <= dist(p) <= SUCCESS_RADIUS_M and heading_error(p, t.x, t.z) <= 30)
    outside = next(p for p in poses if SUCCESS_RADIUS_M + 0.05 <= dist(p) <= 1.8 and heading_error(p, t.x, t.z) <= 30)
    away = next(p for p in poses if dist(p) <= 1.0 and heading_error(p, t.x, t.z) >= 90)
    outcomes = {}
    for name, pose in (("inside", inside), ("outside", outside), ("away", away)):
        task = world.make_task(episode)
        task.pose = pose
        task.step("Stop")
        outcomes[name] = task.success
    assert outcomes == {"inside": True, "outside": False, "away": False}
    task = world.make_task(episode)
    task.pose = inside
    task.step("RotateLeft")
    task.step("RotateRight")  # at the goal, but never stopped
    assert task.at_goal() and not task.success


def test_films_look_around_is_three_steps_ending_in_a_left_turn():
    """FILM's action 5 (LookDownUpLeft, from ``film_exact`` at a stop short of its goal): look down and up,
    which move nothing on the map, then RotateLeft; all three count towards the step budget. Played by
    FILM's own planner through the slot, an episode's actions are the world's action names only."""
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from adapters.film.film_exact import FILMExact

    world = AlfredNavWorld(AlfredNavWorldConfig(observability="full"))
    episode = world.example_episodes(1)[0]
    task = world.make_task(episode)
    start = task.pose
    task.step("LookDownUpLeft")
    assert task.actions == ["LookDown", "LookUp", "RotateLeft"] and len(task.poses) == 4
    assert task.poses[1] == task.poses[2] == start and task.pose == start.turned("RotateLeft")
    task = world.make_task(episode)
    task.episode.max_steps = 2
    task.step("LookDownUpLeft")  # one step left before the turn: only one look fits
    assert task.actions == ["LookDown", "RotateLeft"] and task.done
    task, _ = world.play(FILMExact(), world.example_episodes(2)[1])
    assert set(task.actions) <= {"MoveAhead", "RotateLeft", "RotateRight", "LookDown", "LookUp", "Stop"}
    assert len(task.poses) == len(task.actions) + 1


def test_extra_states_come_only_from_episodes_whose_target_has_several_instances():
    from collections import Counter

    from adapters.alfred.training import instruction_text, train_episodes, training_set
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.config import DataConfig

    data = DataConfig(episodes=24, seed=3, states_per_episode=1)
    world = AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0))
    several = {instruction_text(ep): sum(t == ep.target.type for t, _ in scene.objects) > 1
               for ep, scene in train_episodes(world, data, print)}
    assert any(several.values()) and not all(several.values())  # the fixture holds both kinds
    count = lambda ds: Counter(ds.instructions[i] for i in ds.instruction_ids)  # noqa: E731
    plain = count(training_set(world, data, progress=False))
    more = count(training_set(AlfredNavWorld(AlfredNavWorldConfig(train_full_fraction=1.0,
                                                                  train_multi_instance_states=4)),
                              data, progress=False))
    for text, multi in several.items():
        assert (more[text] > plain[text]) if multi else (more[text] == plain[text]), text
