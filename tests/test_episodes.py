import json

import pytest

from adapters.compile.episodes import EpisodeError, episode_line, parse_episode, read_episodes
from adapters.compile.generator import generate_episodes

GOLDEN = ('{"format": 1, "id": "mo1g-000001", "setting": "mo1g", "size": [16, 16], "agent": [3, 4], '
          '"obstacles": [[5, 5], [6, 5]], "objects": [{"name": "apple", "cell": [10, 2]}, '
          '{"name": "kiwi", "cell": [1, 1]}], "instruction": "Go to the apple.", "target": "apple", '
          '"reference": null, "view_radius": null, "max_steps": 64}')


def test_golden_line_round_trips_exactly():
    ep = parse_episode(GOLDEN, 1)
    assert ep.agent == (3, 4) and ep.object_cell("kiwi") == (1, 1)
    assert json.loads(episode_line(ep)) == json.loads(GOLDEN)
    assert episode_line(ep) == GOLDEN


def _bad(**change):
    data = json.loads(GOLDEN)
    data.update(change)
    return json.dumps(data)


@pytest.mark.parametrize("line, pattern", [
    ("{not json", r"line 7: not valid JSON"),
    ("[1, 2]", r"line 7: an episode must be a JSON object"),
    (_bad(agent=[20, 1]), r"line 7 \(mo1g-000001\): field 'agent': cell \[20, 1\] is outside the 16 x 16 grid"),
    (_bad(obstacles=[[3, 16]]), r"field 'obstacles': cell \[3, 16\] is outside"),
    (_bad(target="pear"), r"field 'target': 'pear' is not among the objects"),
    (_bad(format=2), r"field 'format'"),
    (_bad(setting="mo3g"), r"field 'setting'"),
    (_bad(colour="red"), r"field 'colour': unknown field"),
    (_bad(max_steps=0), r"field 'max_steps'"),
    (_bad(setting="p-mo2g", reference="apple"), r"field 'view_radius'"),
    (_bad(obstacles=[[3, 4]]), r"field 'agent': cell \[3, 4\] is an obstacle"),
])
def test_bad_lines_name_line_and_field(line, pattern):
    with pytest.raises(EpisodeError, match=pattern):
        parse_episode(line, 7)


def test_reader_reports_bad_lines_and_goes_on(tmp_path):
    f = tmp_path / "eps.jsonl"
    f.write_text(GOLDEN + "\n" + _bad(agent=[-1, 0]) + "\n\n" + "oops\n" + GOLDEN.replace("000001", "000002") + "\n")
    items = list(read_episodes(f))
    assert [type(i).__name__ for i in items] == ["Episode", "EpisodeError", "EpisodeError", "Episode"]
    assert "line 2" in str(items[1]) and "line 4" in str(items[2])


@pytest.mark.parametrize("setting", ["mo1g", "p-mo2g"])
def test_generated_episodes_are_valid_and_seeded(setting):
    a = generate_episodes(setting, 20, seed=5)
    b = generate_episodes(setting, 20, seed=5)
    assert [episode_line(e) for e in a] == [episode_line(e) for e in b]
    for ep in a:
        parse_episode(episode_line(ep))  # validates
        assert 3 <= len(ep.obstacles) <= 10 and 5 <= len(ep.objects) <= 8


def test_p_mo2g_geometry_follows_the_spec():
    from film_pip.grid import chebyshev, compass_direction

    for ep in generate_episodes("p-mo2g", 50, seed=1):
        agent, tgt, ref = ep.agent, ep.object_cell(ep.target), ep.object_cell(ep.reference)
        assert 6 < chebyshev(agent, tgt) <= 12
        assert chebyshev(agent, ref) <= 6 and chebyshev(ref, tgt) <= 6
        assert ep.instruction == (f"First, go to the {ep.reference}. Then, go "
                                  f"{compass_direction(ref, tgt)} to find the {ep.target}.")


def test_compass_directions():
    from film_pip.grid import compass_direction

    assert compass_direction((5, 5), (0, 5)) == "north"
    assert compass_direction((5, 5), (5, 9)) == "east"
    assert compass_direction((5, 5), (9, 1)) == "southwest"
    assert compass_direction((5, 5), (2, 8)) == "northeast"


ALFRED_GOLDEN = {
    "format": 1, "id": "valid_unseen/t/trial_1/0/0", "split": "valid_unseen", "floor_plan": "FloorPlan308",
    "ann": 0, "subgoal": 0, "start": {"x": 0.5, "z": -1.0, "rotation": 0},
    "instruction": "Turn to the left and face the desk.", "task_desc": "Hold the clock and turn on the lamp.",
    "target": {"type": "AlarmClock", "object_id": "AlarmClock|-00.82|+00.86|-01.36",
               "position": {"x": -0.82, "y": 0.86, "z": -1.36}},
    "expert_actions": ["RotateLeft", "LookDown", "MoveAhead", "LookUp"], "max_steps": 100}


def test_alfred_line_accepts_look_actions_without_counting_them():
    from adapters.alfred.episodes import parse_episode as parse_alfred

    ep = parse_alfred(json.dumps(ALFRED_GOLDEN), 3)
    assert ep.expert_actions == ["RotateLeft", "MoveAhead"]
    with pytest.raises(EpisodeError, match=r"line 3 .*field 'expert_actions.0'"):
        parse_alfred(json.dumps({**ALFRED_GOLDEN, "expert_actions": ["Jump"]}), 3)
