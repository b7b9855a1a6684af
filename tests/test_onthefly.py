import numpy as np

from adapters.compile.generator import generate_episodes
from adapters.compile.task import CompileTask
from film_pip.config import OnTheFlyConfig
from film_pip.onthefly import run_lockstep
from film_pip.planners.fmm import FMMPlanner
from film_pip.planners.pip import PIPConfig, PIPPlanner


class Counting(FMMPlanner):
    def __init__(self):
        super().__init__()
        self.requests = 0

    def plan_batch(self, requests):
        self.requests += len(requests)
        return super().plan_batch(requests)


def _tasks(setting, n=12, seed=21):
    return [CompileTask(e) for e in generate_episodes(setting, n, seed=seed)]


def test_replan_every_controls_the_number_of_plans():
    counts = {}
    for k in (1, 3):
        tasks = _tasks("mo1g")
        stats = run_lockstep(tasks, Counting(), OnTheFlyConfig(replan_every=k))
        assert all(t.success for t in tasks)
        counts[k] = sum(s.replans for s in stats)
        for t, s in zip(tasks, stats):
            assert s.replans == -(-t.steps // k)  # one plan per k moves, rounded up
    assert counts[1] > counts[3]


def test_changed_trigger_replans_only_on_news():
    tasks = _tasks("p-mo2g")
    stats = run_lockstep(tasks, Counting(), OnTheFlyConfig(trigger="changed"))
    assert all(t.success for t in tasks)
    assert all(s.replans < t.steps for t, s in zip(tasks, stats))
    assert np.mean([s.replans for s in stats]) >= 2  # at least the first plan and the target sighting


def test_fmm_explores_in_the_instructed_direction_when_the_target_is_far():
    from adapters.compile.episodes import Episode, ObjectSpec

    ep = Episode(format=1, id="far", setting="p-mo2g", size=(16, 16), agent=(0, 0), obstacles=[(5, 5)],
                 objects=[ObjectSpec(name="apple", cell=(15, 15)), ObjectSpec(name="lettuce", cell=(2, 2))],
                 instruction="First, go to the lettuce. Then, go southeast to find the apple.",
                 target="apple", reference="lettuce", view_radius=3, max_steps=64)
    tasks = [CompileTask(ep)]
    run_lockstep(tasks, FMMPlanner(), OnTheFlyConfig(replan_every=1))
    assert tasks[0].success and tasks[0].reference_cell in tasks[0].trajectory


def test_pip_warm_start_uses_fewer_denoiser_calls(tiny_model_cfg, onehot_encoder):
    from film_pip.models.pipeline_pip import PIPPipeline

    pipe = PIPPipeline.create(tiny_model_cfg, onehot_encoder, ["apple"], (16, 16))
    calls = {}
    for warm in (False, True):
        planner = PIPPlanner(PIPConfig(num_inference_steps=5, warm_start=warm, warm_strength=0.4), pipeline=pipe)
        tasks = _tasks("p-mo2g", n=4)
        stats = run_lockstep(tasks, planner, OnTheFlyConfig(replan_every=1))
        assert sum(t.collisions for t in tasks) == 0  # even an untrained model never collides
        calls[warm] = sum(s.denoiser_calls for s in stats) / sum(s.replans for s in stats)
    assert calls[False] == 5 and calls[True] < 3


class StraightUp(FMMPlanner):
    """A planner that ignores the map: every route is 'up' until the edge."""

    def plan_batch(self, requests):
        plans = super().plan_batch(requests)
        for plan, req in zip(plans, requests):
            plan.actions = [0] * 30
        return plans


def test_refused_moves_are_counted_so_zero_collisions_says_what_it_means():
    from film_pip.planners.oracle import OraclePlanner

    blind = _tasks("mo1g", n=6)
    stats = run_lockstep(blind, StraightUp(), OnTheFlyConfig(retries=1))
    assert all(t.collisions == 0 for t in blind), "the loop refuses known obstacles: no collision is counted"
    assert all(s.refused_moves >= 1 for s in stats), "the refused moves must show"
    assert not any(t.success for t in blind)
    oracle = _tasks("mo1g", n=6)
    assert sum(s.refused_moves for s in run_lockstep(oracle, OraclePlanner(), OnTheFlyConfig())) == 0
