"""The World contract (film_pip/world.py): check_world on the registered worlds, and a checker that
catches a world breaking it."""

import json

import pytest

from film_pip import registry
from film_pip.world import CapabilityError, World, declared_but_missing
from film_pip.world_checker import WorldCheckError, check_world


@pytest.mark.parametrize("name, passes", [
    ("compile", {"episodes", "evaluate", "generate", "training_set", "plan", "viz", "expert_rollouts"}),
    ("kuka", {"episodes", "evaluate", "generate", "training_set", "plan", "pick_place_rollouts"}),
    ("alfred_nav", {"episodes", "evaluate", "training_set"}),
    ("replica", {"episodes", "evaluate"}),
])
def test_check_world_passes_on_the_registered_worlds(name, passes):
    world = registry.worlds.get(name)()
    assert set(check_world(world, n=2)) == passes


def test_every_registered_world_declares_what_it_overrides():
    for name in registry.worlds.names():
        cls = registry.worlds.get(name)
        assert issubclass(cls, World), name
        assert declared_but_missing(cls) == [], name


def test_a_capability_not_offered_is_a_one_line_error():
    world = registry.worlds.get("replica")()
    with pytest.raises(CapabilityError, match=r"world 'replica' does not support film-pip plan \(it offers: run, train\)"):
        world.require("plan", "plan")


def test_check_world_catches_a_world_that_breaks_the_contract():
    compile_world = registry.worlds.get("compile")

    class LosesEpisodes(compile_world):
        def read(self, path):  # drops the error of a bad line and the last episode
            items = [i for i in super().read(path) if not isinstance(i, Exception)]
            return iter(items[:-1])

    class DeclaresWithoutDoing(compile_world):
        capabilities = compile_world.capabilities | {"run"}

    class WritesTwoLines(compile_world):
        def evaluate(self, planner, items, otf=None, **kwargs):
            summary = super().evaluate(planner, items, otf, **kwargs)
            with open(kwargs["output"], "a") as f:
                f.write(json.dumps({"id": "again"}) + "\n")
            return summary

    with pytest.raises(WorldCheckError, match="episodes: episodes do not survive"):
        check_world(LosesEpisodes())
    with pytest.raises(WorldCheckError, match=r"declares 'run' but does not override run\(\)"):
        check_world(DeclaresWithoutDoing())
    with pytest.raises(WorldCheckError, match="evaluate: one result line with an id expected"):
        check_world(WritesTwoLines())
