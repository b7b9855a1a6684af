"""When the target first came onto the agent's map (``first_seen_step``), and the summary's split by it."""

import json

from adapters.alfred.data import AlfredDataError, iter_trajectories
from adapters.alfred.episodes import EpisodeError, build_episodes
from adapters.alfred.summary import summarize


def _episodes(split="valid_unseen", limit=2):
    out = []
    for traj in iter_trajectories(split, limit=limit):
        if not isinstance(traj, AlfredDataError):
            out += [e for e in build_episodes(traj) if not isinstance(e, EpisodeError)]
    return out


def test_first_seen_step_is_the_step_the_target_came_into_view():
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig
    from film_pip.planners.expert import ExpertPlanner

    full = AlfredNavWorld(AlfredNavWorldConfig(observability="full"))
    partial = AlfredNavWorld(AlfredNavWorldConfig(observability="partial"))
    episodes = _episodes()
    assert all(full.play(ExpertPlanner(), ep)[1]["first_seen_step"] == 0 for ep in episodes)
    later = 0
    for ep in episodes:
        task, stats = partial.play(ExpertPlanner(), ep)
        k = stats["first_seen_step"]
        replay = partial.make_task(ep)
        assert replay.target_found() == (k == 0), ep.id
        if k in (0, None):
            continue
        later += 1
        for action in task.actions[: k - 1]:
            replay.step(action)
        assert not replay.target_found(), ep.id  # not one step earlier
        replay.step(task.actions[k - 1])
        assert replay.target_found(), ep.id
    assert later, "no episode of the slice starts with its target out of view"


def test_summary_splits_sr_by_whether_the_target_was_in_view_at_the_start(tmp_path):
    rows = [("a/0", True, 0), ("a/1", False, 4), ("a/2", True, 9), ("a/3", False, None), ("a/4", True, "absent")]
    results, metrics = tmp_path / "r.jsonl", tmp_path / "r.metrics.jsonl"
    results.write_text("".join(json.dumps({"id": i, "success": s, "steps": 10, "collisions": 0}) + "\n"
                               for i, s, _ in rows))
    metrics.write_text("".join(json.dumps({"id": i, "expert_steps": 10, **({} if k == "absent" else
                                                                            {"first_seen_step": k})}) + "\n"
                               for i, _, k in rows))
    s = summarize(results, metrics)
    assert s["sr"] == 60.0
    assert s["episodes_unseen_at_start"] == 3 and abs(s["sr_unseen_at_start"] - 100 / 3) < 1e-9
    assert s["sr_seen_at_start"] == 100.0 and s["never_seen"] == 1
    metrics.write_text("".join(json.dumps({"id": i, "expert_steps": 10}) + "\n" for i, _, _ in rows))
    assert "sr_unseen_at_start" not in summarize(results, metrics)  # older files: no split


def test_a_move_into_a_cell_the_map_showed_blocked_counts_as_a_known_collision():
    from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig

    for observability in ("full", "partial"):
        world = AlfredNavWorld(AlfredNavWorldConfig(observability=observability))
        task = world.make_task(_episodes(limit=1)[0])
        for _ in range(60):  # straight ahead until a wall stops the agent
            if observability == "partial":
                task.observed[:] = False  # the map has not seen what is ahead
            task.step("MoveAhead")
            if task.collisions:
                break
        assert task.collisions == 1
        assert task.known_collisions == (1 if observability == "full" else 0)
