"""Instance grounding: the instance of the goal type beside what the step's words name (adapters/film/instance_grounding.py)."""

import numpy as np
import pytest

from adapters.film.instance_grounding import is_named, named_instances, text_words
from film_pip.types import PlanRequest

NAMES = ["free", "obstacle", "agent", "unknown", "apple", "dining table", "sink basin", "fridge"]


def _request(apples=((2, 2), (2, 12), (12, 12)), instruction="", extra=()):
    labels = np.zeros((16, 16), np.int64)
    labels[1:4, 0:5] = 5  # a dining table round the first apple
    labels[13:15, 10:15] = 6  # a sink basin under the third
    for cell in apples:
        labels[cell] = 4
    for (r, c), k in extra:
        labels[r, c] = k
    return PlanRequest(labels=labels, label_names=NAMES, passable=np.ones((16, 16), bool), agent=(8, 8),
                       instruction=instruction)


def test_the_instance_beside_the_named_receptacle_is_the_one_given():
    table = named_instances(_request(), "Apple", "Pick up the apple on the white table.", radius_cells=1)
    assert table is not None and table[2, 2] == 1 and table[2, 12] == 0 and table[12, 12] == 0
    sink = named_instances(_request(), "Apple", "Take the apples out of the sink", radius_cells=1)
    assert sink[12, 12] == 1 and sink.sum() == 1
    both = named_instances(_request(), "Apple", "the apple by the sink or the table", radius_cells=1)
    assert both[2, 2] == both[12, 12] == 1 and both[2, 12] == 0  # a tie: both, never the unnamed one


@pytest.mark.parametrize("text, apples", [
    ("Pick up the apple.", ((2, 2), (2, 12))),  # nothing named
    ("Pick up the apple from the fridge.", ((2, 2), (2, 12))),  # named, but not on the map
    ("Pick up the apple on the table.", ((2, 2),)),  # one instance: nothing to choose
    ("Pick up the apple on the table.", ((2, 2), (3, 3))),  # one connected instance
])
def test_no_goal_is_given_where_the_words_tell_no_instance_apart(text, apples):
    assert named_instances(_request(apples), "Apple", text, radius_cells=1) is None


def test_every_instance_beside_the_named_thing_is_no_choice():
    two = _request(((2, 2), (2, 4)), extra=())
    two.labels[2, 3] = 5  # the table parts the two apples
    assert named_instances(two, "Apple", "the apple on the table", radius_cells=1) is None
    assert named_instances(_request(), "Mug", "the mug on the table", radius_cells=1) is None  # no mug on the map


def test_words_name_labels_by_their_own_words():
    words = text_words("Walk to the sinks and the Counters, then the glass")
    assert {"sink", "counter", "glass"} <= words
    assert is_named("sink basin", words) and is_named("counter top", words) and not is_named("dining table", words)
    assert not is_named("counter top", text_words("the top shelf"))  # "top" alone names no counter


@pytest.mark.parametrize("ground", [True, False])
def test_the_slot_gives_pip_the_named_instance_only_when_asked(ground):
    from adapters.film.arrival import ArrivalConfig
    from adapters.film.planner import FILMPlanner
    from tests.test_film_slot import inputs, known_goal_recorder

    backend = known_goal_recorder()
    slot = FILMPlanner(backend, arrival=ArrivalConfig(ground_instances=ground))
    slot.reset({"instruction": "Turn around.", "next_step": "Pick up the apple from the sink.",
                "task_desc": "Put an apple on the dining table.", "categories": ["Apple", "SinkBasin", "DiningTable"],
                "goal_type": "Apple"})
    inp = inputs((122, 122), 0.0, goal_cell=(40, 40))
    inp["goal"][40, 200] = 1.0
    inp["sem_map_pred"] = np.zeros((3, 240, 240), np.float32)
    inp["sem_map_pred"][0][inp["goal"] > 0] = 1.0  # two apples, far apart
    inp["sem_map_pred"][1, 45:55, 195:205] = 1.0  # a sink beside the second
    inp["sem_map_pred"][2, 25:35, 25:60] = 1.0  # the task's table beside the first: the task does not choose
    slot.plan(inp)
    given = backend.known[0]
    if not ground:
        assert given is None
    else:
        assert given is not None and given[40 // 5, 200 // 5] == 1 and given[40 // 5, 40 // 5] == 0
