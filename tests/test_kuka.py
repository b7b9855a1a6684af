"""The pybullet Kuka world: episodes and their checks, the metric, the scripted expert, check_env."""

import json

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from adapters.kuka.canvas import SIZE, cell_of, centre_of
from adapters.kuka.env import KukaEnv
from adapters.kuka.episodes import CUBE, EpisodeError, generate_episode, parse_episode, read_episodes
from adapters.kuka.metric import holds, satisfied
from adapters.kuka.psi import MIN_TIP_Z, pick_and_place, read_plan
from adapters.kuka.sim import KukaScene
from adapters.kuka.task import KukaTask, expert_move

LINE = {"format": 1, "id": "stack-000001", "task": "stack", "mode": "multi",
        "blocks": {"red": [0.55, -0.15], "green": [0.45, 0.1], "blue": [0.6, 0.2], "yellow": [0.5, -0.25]},
        "constraints": [["green", "red"], ["blue", "green"], ["yellow", "blue"]],
        "instructions": ["Stack green cube on top of red cube.", "Stack blue cube on top of green cube.",
                         "Stack yellow cube on top of blue cube."]}


def test_design_example_line_parses_and_round_trips():
    ep = parse_episode(json.dumps(LINE))
    assert ep.order() == [("green", "red"), ("blue", "green"), ("yellow", "blue")]
    assert parse_episode(ep.line()).blocks == ep.blocks


@pytest.mark.parametrize("change, field_name", [
    ({"blocks": {**LINE["blocks"], "purple": [0.5, 0.0]}}, "blocks.purple"),
    ({"blocks": {**LINE["blocks"], "green": [0.56, -0.12]}}, "blocks.green"),  # overlaps red
    ({"blocks": {**LINE["blocks"], "blue": [0.8, 0.2]}}, "blocks.blue"),  # outside the workspace
    ({"constraints": [["green", "red"], ["blue", "red"], ["yellow", "blue"]]}, "constraints"),  # two on red
    ({"constraints": [["green", "red"], ["red", "green"], ["yellow", "blue"]]}, "constraints"),  # a cycle
    ({"constraints": [["green", "red"], ["blue", "pink"], ["yellow", "blue"]]}, "constraints[1]"),
    ({"task": "juggle"}, "task"),
    # bad language: an empty one, a colour the scene lacks, garbage, another language, a cube left out
    ({"instructions": ["", *LINE["instructions"][1:]]}, "instructions[0]"),
    ({"instructions": ["Stack purple cube on top of red cube.", *LINE["instructions"][1:]]}, "instructions[0]"),
    ({"instructions": [*LINE["instructions"][:2], "qwzx vlop !!"]}, "instructions[2]"),
    ({"instructions": ["Pon el cubo verde sobre el rojo.", *LINE["instructions"][1:]]}, "instructions[0]"),
    ({"instructions": [LINE["instructions"][0], "Put the blue cube on top of it.", LINE["instructions"][2]]},
     "instructions[1]"),
    ({"instructions": LINE["instructions"][:2]}, "instructions"),
    # a contradictory pair in one rearrange episode: red on blue and blue on red
    ({"task": "rearrange", "constraints": [["red", "blue"], ["blue", "red"]],
      "instructions": ["Put red on blue.", "Put blue on red."]}, "constraints"),
])
def test_bad_episode_is_one_clear_error_naming_the_field(change, field_name):
    with pytest.raises(EpisodeError) as err:
        parse_episode({**LINE, **change}, "eps.jsonl:3")
    assert err.value.field == field_name and "eps.jsonl:3" in str(err.value)


def test_reading_a_file_reports_bad_lines_and_goes_on(tmp_path):
    f = tmp_path / "eps.jsonl"
    f.write_text(json.dumps(LINE) + "\n{not json\n" + generate_episode("rearrange", "single", 0, 1).line() + "\n")
    items = list(read_episodes(f))
    assert [type(i).__name__ for i in items] == ["KukaEpisode", "EpisodeError", "KukaEpisode"]


def test_generated_episodes_are_valid_and_seeded():
    for task in ("stack", "rearrange"):
        for mode in ("single", "multi"):
            a = generate_episode(task, mode, 7, 3)
            assert parse_episode(a.line()).constraints == a.constraints
            assert a.line() == generate_episode(task, mode, 7, 3).line()
    assert len(generate_episode("stack", "multi", 0, 0).constraints) == 3
    assert len(generate_episode("rearrange", "multi", 0, 0).constraints) == 2


def test_metric_on_hand_placed_blocks():
    base = (0.5, 0.0, CUBE / 2)
    assert holds((0.5, 0.0, CUBE * 1.5), base)
    assert holds((0.5 + 0.02, 0.0, CUBE * 1.5), base)  # under half a cube off
    assert not holds((0.5 + 0.03, 0.0, CUBE * 1.5), base)
    assert not holds((0.5, 0.0, CUBE * 2.5), base)  # two cubes up: not on it
    assert not holds((0.5, 0.0, CUBE / 2), base)
    blocks = {"red": base, "green": (0.5, 0.0, 0.075), "blue": (0.6, 0.1, 0.025)}
    assert satisfied([("green", "red"), ("blue", "green")], blocks) == 1
    assert satisfied([("green", "red")], blocks, held="green") == 0


def test_canvas_cells_cover_the_workspace():
    assert cell_of(0.40, -0.30) != cell_of(0.70, 0.30)
    for x, y in ((0.40, -0.30), (0.70, 0.30), (0.55, 0.0)):
        r, c = cell_of(x, y)
        assert 0 <= r < SIZE and 0 <= c < SIZE
        cx, cy = centre_of((r, c))
        assert abs(cx - x) <= 0.0125 + 1e-9 and abs(cy - y) <= 0.0125 + 1e-9


def test_psi_waypoints_stay_over_the_workspace_and_above_the_plane():
    for height in range(4):
        wps = pick_and_place((0.4, -0.3, CUBE / 2), (0.7, 0.3), height)
        assert [w.name for w in wps] == ["approach", "descend", "grasp", "lift", "carry", "place", "release", "retreat"]
        for w in wps:
            x, y, z = w.xyz
            assert 0.35 <= x <= 0.75 and -0.35 <= y <= 0.35 and z >= MIN_TIP_Z
        assert wps[5].xyz[2] > (height + 1) * CUBE


@pytest.mark.filterwarnings("error")  # an empty footprint once gave a mean of an empty slice
def test_read_plan_takes_roles_from_the_goal_channel():
    from adapters.kuka.canvas import footprint

    blocks = {"red": (0.45, -0.2, CUBE / 2), "green": (0.6, 0.1, CUBE / 2), "blue": (0.5, 0.2, CUBE / 2),
              "yellow": (0.9, 0.6, CUBE / 2)}  # yellow was knocked off the canvas: it has no cells
    path, goal = np.zeros((SIZE, SIZE)), np.zeros((SIZE, SIZE))
    for c in footprint(*blocks["red"][:2]) + footprint(*blocks["green"][:2])[:1]:
        path[c] = 1.0
    for c in footprint(*blocks["green"][:2]):
        goal[c] = 1.0
    assert read_plan(path, goal, blocks) == ("red", cell_of(0.6, 0.1))  # red goes onto green
    goal[:] = 0.0
    goal[3, 3:5] = 1.0  # the goal on free cells: put the cube down on the 2 x 2 cells most painted
    goal[4, 4] = 0.5
    assert read_plan(path, goal, blocks) == ("red", (3, 3))


def test_expert_solves_20_random_episodes():
    scene = KukaScene()
    for i in range(20):
        ep = generate_episode(("stack", "rearrange")[i % 2], ("single", "multi")[(i // 2) % 2], i, 11)
        task = KukaTask(ep, scene)
        while not task.done:
            task.move(*expert_move(task))
        assert task.satisfied == task.total, task.result_line()
        assert len(task.moves) == task.total
    scene.close()


def test_check_env_and_a_rendered_frame():
    env = KukaEnv(render_mode="rgb_array")
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs["blocks"].shape == (4, 3) and np.allclose(obs["blocks"][:, 2], CUBE / 2, atol=2e-3)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.std() > 5
    env.close()


def test_recorded_episode_replays_to_the_same_final_block_poses():
    """Regression: tests/data/make_kuka_replay.py recorded the expert's moves and the poses after each."""
    from pathlib import Path

    rec = json.loads((Path(__file__).parent / "data" / "kuka_replay" / "stack-multi.json").read_text())
    task = KukaTask(parse_episode(rec["episode"]), KukaScene())
    for (pick, place), state in zip(rec["moves"], rec["states"]):
        task.move(tuple(pick), tuple(place))
        for name, xyz in task.blocks().items():
            assert np.allclose(xyz, state[name], atol=1e-3), (name, xyz, state[name])
    assert task.satisfied == rec["satisfied"] == task.total


def test_pip_trains_on_kuka_states_and_plays_through_psi(tmp_path):
    """A tiny PIP trained two steps on expert states, then played in the physics world."""
    from adapters.kuka.world import KukaWorld
    from film_pip.config import load_config
    from film_pip.planners.pip import PIPConfig, PIPPlanner
    from film_pip.training import train
    from tests.conftest import TINY_MODEL

    cfg = load_config(raw={
        "world": {"type": "kuka"}, "planner": {"type": "pip"}, "text_encoder": {"type": "onehot"},
        "model": dict(TINY_MODEL), "data": {"episodes": 8, "seed": 3},
        "train": {"output_dir": str(tmp_path / "run"), "max_steps": 2, "batch_size": 4, "warmup_steps": 1}})
    final = train(cfg, progress=False, log=lambda _: None)
    world = KukaWorld()
    eps = [generate_episode("rearrange", "single", i, 5) for i in range(2)]
    summary = world.evaluate(PIPPlanner(PIPConfig(checkpoint=str(final), num_inference_steps=2)), eps,
                             output=tmp_path / "res.jsonl", progress=False, log=lambda _: None)
    lines = [json.loads(line) for line in (tmp_path / "res.jsonl").read_text().splitlines()]
    assert summary["episodes"] == 2 and [set(r) for r in lines] == [{"id", "final_blocks", "satisfied", "total"}] * 2
    assert all(len(r["final_blocks"]["red"]) == 3 and r["total"] == 2 for r in lines)
    assert summary["planning_seconds_per_episode"] > 0 and summary["physics_seconds_per_episode"] > 0


def test_episode_gif_films_the_expert(tmp_path):
    from film_pip.planners.expert import ExpertPlanner
    from adapters.kuka.render import episode_gif
    from adapters.kuka.world import KukaWorld

    out, result = episode_gif(KukaWorld(), ExpertPlanner(), generate_episode("rearrange", "single", 0, 2),
                              tmp_path / "ep.gif", frame_every=240)
    assert out.stat().st_size > 10_000 and result["satisfied"] == result["total"] == 2


@pytest.mark.parametrize("config", ["configs/kuka-stack-onehot.yaml", "configs/kuka-bc.yaml", "configs/kuka-stack.yaml"])
def test_shipped_planner_builds_a_single_mode_tower(config):
    """The shipped one-hot PIP, BC and SI (sentences) checkpoints, in physics, on fresh single-mode stacks."""
    from pathlib import Path

    from adapters.kuka.world import KukaWorld
    from film_pip.config import load_config
    from film_pip.planners import build_planner

    cfg = load_config(Path(__file__).resolve().parents[1] / config, ["world.mode=single"])
    world, planner = KukaWorld(cfg.world), build_planner(cfg.planner)
    lines = [world.play(planner, generate_episode("stack", "single", i, 900, "simple"))[0].result_line()
             for i in range(3)]  # read each result before the next episode resets the shared scene
    assert sum(r["satisfied"] for r in lines) >= 8 and all(r["total"] == 3 for r in lines)


def test_rearrange_order_does_not_depend_on_how_the_constraints_are_listed():
    """Disjoint pairs: the pair whose top comes first in COLOURS goes first, however they are listed."""
    from adapters.kuka.episodes import KukaEpisode

    blocks = {"red": (0.45, -0.2), "green": (0.6, 0.2), "blue": (0.5, 0.0), "yellow": (0.65, -0.1)}
    a = KukaEpisode("a", "rearrange", "multi", blocks, [("yellow", "green"), ("red", "blue")])
    b = KukaEpisode("b", "rearrange", "multi", blocks, [("red", "blue"), ("yellow", "green")])
    assert a.order() == b.order() == [("red", "blue"), ("yellow", "green")]
    assert a.order("listed") == [("yellow", "green"), ("red", "blue")]  # world.expert_order: listed
    with pytest.raises(ValueError, match="ties"):
        a.order("random")


@pytest.mark.parametrize("samples, satisfied", [(1, 0), (3, 1)])
def test_plan_samples_take_the_move_most_plans_read(samples, satisfied):
    """Of three plans, the first puts the cubes the wrong way round and the other two the right way
    round: with one plan the world acts on the first, with three on the move two of them read."""
    from adapters.kuka.canvas import footprint
    from adapters.kuka.world import KukaWorld, KukaWorldConfig
    from film_pip.planners.base import Planner
    from film_pip.types import Plan

    episode = parse_episode({**LINE, "task": "rearrange", "mode": "single", "constraints": [["green", "red"]],
                             "instructions": ["Stack green cube on top of red cube."]})
    top, bottom = "green", "red"

    class PaintsOnePlanPerSample(Planner):
        config_class = KukaWorldConfig  # unused: this planner has no options

        def __init__(self, blocks):
            super().__init__(KukaWorldConfig())
            self.blocks, self.batches = blocks, []

        def paint(self, pick: str, place: str) -> Plan:
            path, goal = np.zeros((SIZE, SIZE)), np.zeros((SIZE, SIZE))
            for c in footprint(*self.blocks[pick][:2]):
                path[c] = 1.0
            for c in footprint(*self.blocks[place][:2]):
                goal[c] = path[c] = 1.0
            return Plan(path_map=path, goal_map=goal, waypoints=[], actions=[])

        def plan(self, request):
            return self.plan_batch([request])[0]

        def plan_batch(self, requests):
            self.batches.append(len(requests))
            return [self.paint(bottom, top)] + [self.paint(top, bottom)] * (len(requests) - 1)

    world = KukaWorld(KukaWorldConfig(task="stack", mode="single", plan_samples=samples))
    blocks = {n: (x, y, CUBE / 2) for n, (x, y) in episode.blocks.items()}
    planner = PaintsOnePlanPerSample(blocks)
    task, stats = world.play(planner, episode)
    assert set(planner.batches) == {samples} and stats["plans"] == len(planner.batches)
    assert task.satisfied == satisfied and task.total == 1


def test_expert_puts_a_misplaced_cube_right_in_physics():
    """After a wrong first move the expert mends it and finishes within the move budget: a pair's top
    set on the other pair's bottom goes straight to its own bottom (3 moves in all); a bottom set on
    the other pair's bottom, hiding it, goes down on the table first (4 moves)."""
    from adapters.kuka.expert import TABLE, next_move

    scene = KukaScene()
    for i in range(4):
        ep = generate_episode("rearrange", "multi", i, 12)
        task = KukaTask(ep, scene, "listed")
        (a, b), (_c, d) = task.build_order
        wrong, mend, moves = ((a, d), (a, b), 3) if i % 2 else ((b, d), (b, TABLE), 4)
        blocks = task.blocks()
        task.move(cell_of(*blocks[wrong[0]][:2]), cell_of(*blocks[wrong[1]][:2]))
        assert task.satisfied == 0
        assert next_move(task.build_order, task.blocks()) == mend
        while not task.done:
            task.move(*expert_move(task))
        assert task.satisfied == task.total == 2, task.result_line()
        assert len(task.moves) == moves
        if mend[1] is TABLE:  # down on the plane, clear of the others, inside the workspace
            x, y, z = task.blocks()[b]
            assert 0.40 - 1e-6 <= x <= 0.70 + 1e-6 and -0.30 - 1e-6 <= y <= 0.30 + 1e-6
            assert abs(z - CUBE / 2) < 0.005
    scene.close()


def test_next_move_on_hand_placed_blocks():
    from adapters.kuka.expert import TABLE, is_clear, next_move

    order = [("green", "red"), ("blue", "green"), ("yellow", "blue")]
    blocks = {"red": (0.5, 0.0, 0.025), "green": (0.6, 0.1, 0.025), "blue": (0.6, 0.1, 0.075),
              "yellow": (0.45, -0.2, 0.025)}  # blue already on green, which is still to go on red
    assert not is_clear(blocks, "green") and is_clear(blocks, "blue")
    assert next_move(order, blocks) == ("blue", TABLE)  # yellow on blue would bury green deeper
    blocks["blue"] = (0.45, -0.2, 0.075)  # blue on yellow instead: it hides nothing needed yet
    assert next_move(order, blocks) == ("green", "red")
    blocks["green"] = (0.5, 0.0, 0.075)
    assert next_move(order, blocks) == ("blue", "green")  # straight off yellow onto green
    blocks["blue"] = (0.5, 0.0, 0.125)
    assert next_move(order, blocks) == ("yellow", "blue")
    blocks.update(yellow=(0.5, 0.0, 0.175))
    assert next_move(order, blocks) == ("yellow", "blue")  # everything holds: the last pair


def test_table_spot_keeps_clear_of_the_others_and_inside_the_workspace():
    from adapters.kuka.canvas import footprint, table_cell, table_corner
    from adapters.kuka.episodes import MIN_SEPARATION
    from adapters.kuka.expert import table_spot

    for i in range(30):
        ep = generate_episode("stack", "multi", i, 13)
        blocks = {n: (x, y, CUBE / 2) for n, (x, y) in ep.blocks.items()}
        top, bottom = ep.constraints[0]
        blocks[top] = (*blocks[bottom][:2], 1.5 * CUBE)
        x, y = table_spot(blocks, top)
        assert 0.40 - 1e-6 <= x <= 0.70 + 1e-6 and -0.30 - 1e-6 <= y <= 0.30 + 1e-6
        assert all(np.hypot(x - u, y - v) >= MIN_SEPARATION for n, (u, v, _) in blocks.items() if n != top)
        assert np.allclose(table_corner(table_cell(x, y)), (x, y))
        assert len(footprint(x, y)) == 4


def test_recovery_states_lead_back_from_one_wrong_move():
    import random

    from adapters.kuka.expert import TABLE
    from adapters.kuka.training import _place, recovery_states

    rng = random.Random(3)
    tabled = 0
    for i in range(40):
        ep = generate_episode(("stack", "rearrange")[i % 2], "multi", i, 5)
        order = ep.order("listed")
        states = recovery_states(ep, rng, "listed")
        assert states
        blocks = states[0][0]
        assert satisfied(order, blocks) < len(order)
        # one wrong move off the expert's states: a raised cube not on the cube the build order puts it
        # on, or else pairs done out of the build order
        raised = [n for n, (_x, _y, z) in blocks.items() if z > CUBE]
        wrong = [n for n in raised if satisfied([c for c in order if c[0] == n], blocks) == 0]
        done = [satisfied([c], blocks) == 1 for c in order]
        assert len(wrong) == 1 or (not wrong and done != sorted(done, reverse=True)), (ep.id, blocks)
        # the labels play back to every constraint within what is left of the move budget
        after = dict(blocks)
        for before, top, bottom in states:
            assert before.keys() == after.keys()
            assert (top, bottom) in order or bottom is TABLE
            tabled += bottom is TABLE
            _place(after, top, bottom, rng)
        assert satisfied(order, after) == len(order)
        assert len(states) < 2 * len(order)
    assert tabled > 0


def test_training_mix_follows_train_tasks_and_train_modes():
    """Each mode of train_modes is drawn with every task of train_tasks, in turn; a name listed twice
    is drawn twice as often."""
    from adapters.kuka.training import training_set
    from adapters.kuka.world import KukaWorld, KukaWorldConfig
    from film_pip.config import DataConfig

    def sentences_per_state(**mix) -> list[int]:
        world = KukaWorld(KukaWorldConfig(**mix))
        data = training_set(world, DataConfig(episodes=12, seed=3), log=lambda _: None, progress=False)
        return [len(data.instructions[i].split(". ")) for i in data.instruction_ids]

    # single mode shows one sentence per state; multi mode all of the episode's (2 or 3)
    assert set(sentences_per_state(train_modes=["single"])) == {1}
    assert min(sentences_per_state(train_modes=["multi"])) >= 2
    mixed = sentences_per_state(train_tasks=["rearrange"], train_modes=["single", "multi", "multi"])
    # 12 rearrange episodes of two constraints each (a state per constraint): 4 single, 8 multi
    assert sorted(mixed) == [1] * 8 + [2] * 16
    with pytest.raises(ValueError, match="train_modes"):
        KukaWorldConfig(train_modes=[])

