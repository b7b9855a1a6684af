"""How often the map level's view shows an episode's target along the expert's own path (issue 3).

    python benchmarks/target_in_view.py --split valid_unseen --trajectories 60 --rows pip fmm

Replays each episode's expert actions under ``world.visibility`` (camera by default) and records
whether the target's type is seen at some pose, and whether it is in view at the start (the same for
every planner: the split of belief search's episodes). ALFRED's expert acts on its target right after the
subgoal, so in THOR it was in view: episodes where it is not are ones no search can find the target
in. With ``--rows`` (tags of ``alfred_bench.py table1`` result files, e.g. ``pip`` for
``alfred-<split>-t<N>-partial-pip.jsonl``), each row's SR is split by both, and its failures are
counted by whether the agent ever saw the target and whether it stopped. Figures go to
``benchmarks/results/target-in-view.json``.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from tqdm.auto import tqdm

from alfred_bench import episode_file
from compile_bench import RESULTS, invocation, machine
from adapters.alfred.episodes import EpisodeError, read_episodes
from adapters.alfred.world import AlfredNavWorld, AlfredNavWorldConfig

ROOT = Path(__file__).resolve().parent.parent


def replay(task, actions: list[str]):
    """Plays a result line's actions on ``task``, yielding after each; FILM's look-around, recorded as
    LookDown, LookUp, RotateLeft, is played as the one action it was."""
    i = 0
    while i < len(actions) and not task.done:
        look = actions[i] == "LookDown"
        task.step("LookDownUpLeft" if look else actions[i])
        i += 3 if look else 1
        yield


def replayed(world: AlfredNavWorld, episode, actions: list[str]) -> tuple:
    """(the task after ``actions`` were played from the start, whether the target's type was seen at some pose)."""
    task = world.make_task(episode)
    found = task.target_found()
    for _ in replay(task, actions):
        found = found or task.target_found()
    return task, found


def sees_target(world: AlfredNavWorld, episode, actions: list[str]) -> bool:
    """Whether the target's type is seen at some pose while ``actions`` are played from the start."""
    return replayed(world, episode, actions)[1]


def expert_sees_target(world: AlfredNavWorld, episodes: list) -> dict[str, bool]:
    return {ep.id: sees_target(world, ep, ep.expert_actions)
            for ep in tqdm(episodes, desc="expert paths", dynamic_ncols=True)}


def failures(world: AlfredNavWorld, episodes: dict, results: list[dict]) -> dict[str, int]:
    """A row's episodes, replayed: for the failed ones, did the agent ever see the target, and did it
    stop or run out of steps; over all, its moves into cells its map already showed blocked."""
    kinds = Counter()
    for r in results:
        if r["id"] not in episodes:
            continue
        task, found = replayed(world, episodes[r["id"]], r["actions"])
        kinds["moves into known obstacles"] += task.known_collisions
        if not r["success"]:
            stopped = bool(r["actions"]) and r["actions"][-1] == "Stop"
            kinds[f"{'seen' if found else 'never seen'}, {'stopped' if stopped else 'out of steps'}"] += 1
    return dict(kinds)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--split", default="valid_unseen")
    p.add_argument("--trajectories", type=int, default=60)
    p.add_argument("--seed", type=int, default=300)
    p.add_argument("--visibility", default="camera", choices=["camera", "ray"])
    p.add_argument("--rows", nargs="*", default=[], help="table1 result tags to split by the expert's view")
    args = p.parse_args()
    path = episode_file(args.split, args.trajectories, args.seed)
    episodes = [e for e in read_episodes(path) if not isinstance(e, EpisodeError)]
    world = AlfredNavWorld(AlfredNavWorldConfig(visibility=args.visibility))
    seen = expert_sees_target(world, episodes)
    at_start = {ep.id: world.make_task(ep).target_found() for ep in episodes}  # the same for every planner
    missed = Counter(e.target.type for e in episodes if not seen[e.id])
    out = {"episodes": len(episodes), "in_view": round(sum(seen.values()) / len(seen), 3),
           "in_view_at_start": round(sum(at_start.values()) / len(at_start), 3),
           "never_in_view_by_type": dict(missed.most_common()), "rows": {}}
    for tag in args.rows:
        results = RESULTS / "runs" / f"alfred-{args.split}-t{args.trajectories}-partial-{tag}.jsonl"
        if not results.is_file():
            print(f"skipping {tag}: no {results.relative_to(ROOT)}")
            continue
        lines = [json.loads(line) for line in results.read_text().splitlines() if line.strip()]
        won = {r["id"]: r["success"] for r in lines}
        parts = {name: [won[i] for i in won if seen.get(i) is want] for name, want in (("in_view", True),
                                                                                      ("never_in_view", False))}
        parts.update({name: [won[i] for i in won if at_start.get(i) is want]
                      for name, want in (("seen_at_start", True), ("unseen_at_start", False))})
        out["rows"][tag] = {name: {"episodes": len(v), "sr": round(100.0 * sum(v) / max(len(v), 1), 1)}
                            for name, v in parts.items()}
        out["rows"][tag]["failures"] = failures(world, {e.id: e for e in episodes}, lines)
    print(json.dumps(out, indent=2))
    name = RESULTS / "target-in-view.json"
    data = json.loads(name.read_text()) if name.is_file() else {}
    data[f"{args.split}, t{args.trajectories}, {args.visibility}"] = {
        **out, "command": invocation(), "machine": machine(), "episodes_file": str(path.relative_to(ROOT))}
    name.write_text(json.dumps(data, indent=2))


if __name__ == "__main__":
    main()
