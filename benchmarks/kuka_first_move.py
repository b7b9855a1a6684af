"""Which first move does a Kuka planner paint, by how the first sentence opens? (multi mode)

    python benchmarks/kuka_first_move.py                       # the shipped language planner (builtin:kuka-language) on multi rearrange
    python benchmarks/kuka_first_move.py --task stack planner.checkpoint=runs/X/final

Each fresh episode's opening scene is painted once, in batches, and read as psi reads it (no physics).
The move is sorted by the roles of its two cubes: t1 / b1 the top and bottom of the constraint the
expert does first, t2 / b2 another constraint's ("right" is t1 onto b1, "table" a cube set down on
the plane). The rows are the first sentence's template and its first colour. Beside them: how close
the text encoder's raw states of t1 and b2 are in a "below" opening, by its first colour. The figures go to
``benchmarks/results/kuka-first-move-<task>.json``.
"""

from __future__ import annotations

import argparse
import collections
import json
import re
from pathlib import Path

from adapters.kuka.canvas import support_at
from adapters.kuka.episodes import COLOURS, generate_episode
from adapters.kuka.psi import read_plan
from adapters.kuka.task import KukaTask
from adapters.kuka.world import KukaWorld
from compile_bench import RESULTS, invocation, machine
from film_pip.config import load_config
from film_pip.planners import build_planner

ROOT = Path(__file__).resolve().parent.parent

SENTENCE = re.compile(r"Stack (\w+) cube (below|on top of) (\w+) cube")


def opening(sentence: str) -> str:
    m = SENTENCE.match(sentence)
    if m is None:
        raise ValueError(f"not a simple instruction: {sentence!r}")
    return f"{m.group(2)}, {m.group(1)} first"


def role_of_move(task: KukaTask, top: str, support: str | None) -> str:
    t1, b1 = task.build_order[0]
    roles = {t1: "t1", b1: "b1"}
    for k, (t, b) in enumerate(task.build_order[1:], start=2):
        roles.setdefault(t, f"t{k}")
        roles.setdefault(b, f"b{k}")
    if (top, support) == (t1, b1):
        return "right"
    return f"{roles[top]} > {'table' if support is None else roles[support]}"


def token_cosines(encoder) -> dict[str, float]:
    """Per first-named (bottom) colour b1 of "Stack b1 cube below t1 cube. Stack t2 cube on top of b2
    cube.": the mean cosine between the encoder's raw states of t1 and b2, over every colour choice."""
    import itertools

    import torch.nn.functional as F

    out = {}
    for b1 in COLOURS:
        cos = []
        for t1, t2, b2 in itertools.permutations([c for c in COLOURS if c != b1]):
            text = f"Stack {b1} cube below {t1} cube. Stack {t2} cube on top of {b2} cube."
            words = encoder.tokenizer.tokenize(text)
            states, _ = encoder.embed_text([text])
            i, j = words.index(t1) + 1, words.index(b2) + 1  # + 1: the [CLS] token
            cos.append(F.cosine_similarity(states[0, i], states[0, j], dim=0).item())
        out[b1] = round(sum(cos) / len(cos), 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", choices=["stack", "rearrange"], default="rearrange")
    ap.add_argument("--n", type=int, default=800, help="fresh episodes")
    ap.add_argument("--seed", type=int, default=900)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--output", type=Path, default=None,
                    help="where the table goes (default benchmarks/results/kuka-first-move-TASK.json)")
    ap.add_argument("overrides", nargs="*", help="config overrides, e.g. planner.checkpoint=DIR")
    args = ap.parse_args()
    cfg = load_config(ROOT / f"configs/kuka-{args.task}.yaml", ["world.mode=multi", *args.overrides])
    world, planner = KukaWorld(cfg.world), build_planner(cfg.planner)
    scenes = []
    for i in range(args.n):  # one physics scene: each task's blocks are read before the next reset
        task = KukaTask(generate_episode(args.task, "multi", i, args.seed), world.scene, cfg.world.expert_order)
        scenes.append((task, task.blocks(), world.request(task)))
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for k in range(0, len(scenes), args.batch):
        batch = scenes[k:k + args.batch]
        for plan, (task, blocks, _) in zip(planner.plan_batch([r for *_, r in batch]), batch):
            top, place = read_plan(plan.path_map, plan.goal_map, blocks)
            support = support_at(blocks, top, place)
            counts[opening(task.episode.instructions[0])][role_of_move(task, top, support)] += 1
    rows = {o: {"episodes": sum(c.values()), "right_pct": round(100 * c["right"] / sum(c.values()), 1),
                "moves": dict(c.most_common())} for o, c in sorted(counts.items())}
    cosines = token_cosines(planner.pipeline.text_encoder) if hasattr(planner.pipeline.text_encoder, "tokenizer") else None
    result = {"command": invocation(), "machine": machine(), "task": args.task, "episodes": args.n,
              "seed": args.seed, "checkpoint": cfg.planner.checkpoint, "rows": rows,
              "token_cosine_t1_b2_by_b1": cosines}
    out = args.output or RESULTS / f"kuka-first-move-{args.task}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    for o, r in rows.items():
        print(f"{o:24s} {r['right_pct']:5.1f} % right of {r['episodes']:3d}  {r['moves']}")
    print("raw token cosine of t1 and b2 after 'Stack b1 cube below t1 cube. ...', by b1:", cosines)


if __name__ == "__main__":
    main()
