import numpy as np
from gymnasium.utils.env_checker import check_env

from adapters.compile import CompileEnv
from adapters.compile.episodes import parse_episode
from adapters.compile.generator import generate_episodes
from adapters.compile.task import CompileTask
from film_pip.config import OnTheFlyConfig
from film_pip.onthefly import run_lockstep
from film_pip.planners.fmm import FMMPlanner
from film_pip.planners.oracle import OraclePlanner
from tests.test_episodes import GOLDEN


def test_check_env_both_settings():
    for setting in ("mo1g", "p-mo2g"):
        check_env(CompileEnv(setting=setting), skip_render_check=True)


def test_gym_registered_ids():
    import gymnasium as gym

    env = gym.make("film_pip/CompILE-P-MO2G-v0")
    obs, info = env.reset(seed=3)
    assert obs["labels"].shape == (16, 16) and "unknown" in info["label_names"]


def test_collision_is_refused_and_counted():
    task = CompileTask(parse_episode(GOLDEN))
    task.agent = (5, 4)
    task.step(3)  # right, into the obstacle at (5, 5)
    assert task.agent == (5, 4) and task.collisions == 1 and not task.success


def test_partial_observability_hides_far_cells():
    ep = generate_episodes("p-mo2g", 1, seed=0)[0]
    task = CompileTask(ep)
    labels = task.labels()
    assert task.label_names[labels[task.target_cell]] == "unknown"
    assert not task.target_seen
    # walking the expert path reveals the target by the reference at the latest
    path = task.expert_path()
    ref_index = path.index(task.reference_cell)
    from film_pip.grid import move_action
    for a, b in zip(path[:ref_index], path[1:ref_index + 1]):
        task.step(move_action(a, b))
    assert task.target_seen


def test_trail_shows_visited_free_cells_but_keeps_objects():
    ep = generate_episodes("p-mo2g", 1, seed=3)[0]
    plain, trail = CompileTask(ep), CompileTask(ep, mark_visited=True)
    assert "visited" not in plain.label_names
    path = trail.expert_path()
    from film_pip.grid import move_action
    stop = path.index(trail.reference_cell) + 2
    for a, b in zip(path[:stop], path[1:stop + 1]):
        trail.step(move_action(a, b))
    names = [trail.label_names[i] for i in trail.labels().ravel()]
    labels = trail.labels()
    assert trail.label_names[labels[path[0]]] == "visited"
    assert trail.label_names[labels[trail.reference_cell]] == ep.reference
    assert trail.label_names[labels[trail.agent]] == "agent"
    assert names.count("visited") == len(set(path[:stop])) - 1  # every cell walked but the reference


def _run(planner, setting, n=30, seed=11):
    eps = generate_episodes(setting, n, seed=seed)
    tasks = [CompileTask(e) for e in eps]
    stats = run_lockstep(tasks, planner, OnTheFlyConfig(replan_every=1))
    return tasks, stats


def test_oracle_solves_everything_by_the_shortest_path():
    for setting in ("mo1g", "p-mo2g"):
        tasks, _ = _run(OraclePlanner(), setting)
        assert all(t.success for t in tasks)


def test_fmm_solves_mo1g_and_p_mo2g():
    for setting in ("mo1g", "p-mo2g"):
        tasks, stats = _run(FMMPlanner(), setting)
        assert np.mean([t.success for t in tasks]) == 1.0, setting
        assert sum(t.collisions for t in tasks) == 0


def test_unreachable_target_is_a_failure_not_a_crash():
    ep = parse_episode(GOLDEN.replace('"obstacles": [[5, 5], [6, 5]]',
                                      '"obstacles": [[9, 2], [11, 2], [10, 1], [10, 3]]'))
    tasks = [CompileTask(ep)]
    stats = run_lockstep(tasks, FMMPlanner(), OnTheFlyConfig())
    assert not tasks[0].success and stats[0].stopped


def test_n_shot_limits_plans():
    tasks, stats = _run(FMMPlanner(), "p-mo2g", n=10)
    eps = generate_episodes("p-mo2g", 10, seed=11)
    tasks = [CompileTask(e) for e in eps]
    stats = run_lockstep(tasks, FMMPlanner(), OnTheFlyConfig(shots=1))
    assert all(s.replans == 1 for s in stats)


def test_gymnasium_makes_every_id_in_a_fresh_process():
    """As the README says: the module prefix registers film-pip's ids, no import of our own first."""
    import subprocess
    import sys

    code = ("import gymnasium as gym\n"
            "for i in ('film_pip/CompILE-MO1G-v0', 'film_pip/CompILE-P-MO2G-v0', 'film_pip/Kuka-v0'):\n"
            "    env = gym.make('adapters.envs:' + i)\n"
            "    print(i, env.spec.id)\n"
            "    env.close()\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.count("film_pip/") == 6
    bare = subprocess.run([sys.executable, "-c", "import gymnasium as gym; gym.make('film_pip/Kuka-v0')"],
                          capture_output=True, text=True, timeout=300)
    assert bare.returncode != 0 and "Namespace film_pip not found" in bare.stderr  # why the prefix is needed


def test_reaching_the_target_after_a_collision_is_a_failure():
    """The success rule: the target entered with no collision on the way; the same walk without the bump
    succeeds, so a rule that ignored collisions fails here."""
    from film_pip.grid import canonical_path, path_actions

    episode = parse_episode(GOLDEN)
    clean, bumped = CompileTask(episode), CompileTask(episode)
    for task in (clean, bumped):
        task.agent = (5, 4)  # the obstacle at (5, 5) is to its right
    route = path_actions(canonical_path(~clean.obstacles, clean.agent, clean.target_cell))
    for task, actions in ((clean, route), (bumped, [3] + route)):
        for action in actions:
            task.step(action)
    assert clean.agent == clean.target_cell and clean.success and clean.collisions == 0
    assert bumped.agent == bumped.target_cell and bumped.collisions == 1 and not bumped.success
