"""``check_world``: every capability a world declares, exercised on a tiny input.

In the spirit of Gymnasium's ``check_env``: it does not judge a world's quality, only that it keeps
the contract of ``film_pip.world`` (episodes round-trip through their file format, a bad line is an
error naming its line, evaluation appends one result per episode and resumes, the declared
capabilities answer). It raises ``WorldCheckError`` with every problem found, one per line.
"""

from __future__ import annotations

import json
import re
import tempfile
from pathlib import Path

from film_pip.world import World, declared_but_missing


class WorldCheckError(AssertionError):
    """A world broke the contract; the message lists each problem on its own line."""


def check_world(world: World, n: int = 2) -> list[str]:
    """Run the checks; return the names of the checks passed, or raise ``WorldCheckError``."""
    problems = [f"{type(world).__name__}: {p}" for p in declared_but_missing(type(world))]
    passed = []

    def attempt(name: str, fn) -> None:
        try:
            fn()
            passed.append(name)
        except WorldCheckError as err:
            problems.append(f"{name}: {err}")
        except Exception as err:  # noqa: BLE001 - a check reports every failure, whatever it is
            problems.append(f"{name}: {type(err).__name__}: {err}")

    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        episodes = world.example_episodes(n)
        if not episodes:
            problems.append("example_episodes: no episodes")
        path = tmp / "episodes.jsonl"

        def episodes_round_trip() -> None:
            lines = [world.episode_line(e) for e in episodes]
            path.write_text("".join(line + "\n" for line in lines) + '{"format": 1, "id": "broken"\n')
            items = list(world.read(path))
            good = [i for i in items if not isinstance(i, Exception)]
            bad = [i for i in items if isinstance(i, Exception)]
            _expect([world.episode_line(e) for e in good] == lines, "episodes do not survive episode_line -> read")
            last = len(lines) + 1
            _expect(len(bad) == 1 and re.search(rf"(line {last}|:{last})\b", str(bad[0])) is not None,
                    f"a broken last line should be one error naming line {len(lines) + 1}, got {bad}")

        def evaluate() -> None:
            out = tmp / "results.jsonl"
            first = world.evaluate(world.reference_planner(), episodes[:1], output=out, progress=False,
                                   log=lambda _: None)
            again = world.evaluate(world.reference_planner(), episodes[:1], output=out, progress=False,
                                   log=lambda _: None)
            rows = [json.loads(line) for line in out.read_text().splitlines() if line.strip()]
            _expect(len(rows) == 1 and "id" in rows[0], f"one result line with an id expected, got {len(rows)}")
            _expect(first.get("episodes") == again.get("episodes") == 1,
                    f"summary 'episodes' should be 1 before and after a resume, got {first.get('episodes')}, "
                    f"{again.get('episodes')}")
            _expect(out.with_suffix(".summary.json").is_file(), "no OUT.summary.json written")

        def generate() -> None:
            a, b = world.generate(n, 3), world.generate(n, 3)
            _expect(len(a) == n, f"generate({n}, 3) gave {len(a)} episodes")
            _expect([world.episode_line(e) for e in a] == [world.episode_line(e) for e in b],
                    "generate is not deterministic under its seed")

        def training_set() -> None:
            from film_pip.config import DataConfig

            data = world.training_set(DataConfig(episodes=n, seed=0), log=lambda _: None)
            _expect(len(data) > 0, "an empty training set")
            _expect(len(data.vocabulary) > 0 and all(isinstance(v, str) for v in data.vocabulary),
                    "the training set has no label vocabulary")

        def expert_rollouts() -> None:
            from film_pip.config import DataConfig
            from film_pip.types import PlanRequest

            rollouts = [r for r in world.expert_rollouts(DataConfig(episodes=n, seed=0), log=lambda _: None) if r]
            _expect(len(rollouts) > 0, "expert_rollouts gave no rollout")
            steps = [s for r in rollouts for s in r]
            _expect(all(isinstance(q, PlanRequest) and isinstance(a, int) for q, a in steps),
                    "expert_rollouts should give (PlanRequest, int move) pairs")

        def pick_place_rollouts() -> None:
            from film_pip.config import DataConfig
            from film_pip.types import PlanRequest

            objects = world.pick_place_objects()
            rollouts = [r for r in world.pick_place_rollouts(DataConfig(episodes=n, seed=0), log=lambda _: None) if r]
            _expect(len(rollouts) > 0, "pick_place_rollouts gave no rollout")
            steps = [s for r in rollouts for s in r]
            _expect(all(isinstance(q, PlanRequest) and pick in objects and (place is None or place in objects)
                        and pick != place for q, pick, place in steps),
                    f"pick_place_rollouts should give (PlanRequest, pick, place) over {objects} (place None: the table)")
            _expect(all(pick in q.label_names for q, pick, _ in steps),
                    "a pick_place_rollouts move picks an object its view does not show")

        def plan() -> None:
            picture = tmp / "plan.png"
            out = world.plan_once(world.reference_planner(), episodes[0], picture)
            _expect(isinstance(out, dict) and "id" in out, f"plan_once should return a dict with an id, got {out}")
            _expect(picture.is_file() and picture.stat().st_size > 0, "plan_once drew no picture")

        def viz() -> None:
            out = tmp / "viz-results.jsonl"
            path.write_text("".join(world.episode_line(e) + "\n" for e in episodes[:1]))
            world.evaluate(world.reference_planner(), episodes[:1], output=out, progress=False, log=lambda _: None)
            drawn = world.draw_results(out, path, tmp / "viz", limit=1, log=lambda _: None)
            _expect(len(drawn) >= 1 and all(Path(p).is_file() for p in drawn), f"draw_results drew {drawn}")

        if type(world).episode_line is not World.episode_line:
            attempt("episodes", episodes_round_trip)
        attempt("evaluate", evaluate)
        for capability, check in (("generate", generate), ("training_set", training_set), ("plan", plan),
                                  ("viz", viz), ("expert_rollouts", expert_rollouts),
                                  ("pick_place_rollouts", pick_place_rollouts)):
            if world.offers(capability):
                attempt(capability, check)
    if problems:
        raise WorldCheckError("\n".join(problems))
    return passed


def _expect(condition: bool, message: str) -> None:
    if not condition:
        raise WorldCheckError(message)
