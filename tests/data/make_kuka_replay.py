"""Regenerates tests/data/kuka_replay/stack-multi.json: one multi-stack episode played by the scripted
expert, with its moves (pick cell, place cell) and the cube poses after each move.

    python tests/data/make_kuka_replay.py
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from adapters.kuka.episodes import generate_episode  # noqa: E402
from adapters.kuka.sim import KukaScene  # noqa: E402
from adapters.kuka.task import KukaTask, expert_move  # noqa: E402

OUT = ROOT / "tests" / "data" / "kuka_replay" / "stack-multi.json"

if __name__ == "__main__":
    episode = generate_episode("stack", "multi", 0, 42)
    task = KukaTask(episode, KukaScene())
    moves, states = [], []
    while not task.done:
        pick, place = expert_move(task)
        task.move(pick, place)
        moves.append([list(pick), list(place)])
        states.append({n: [round(v, 5) for v in xyz] for n, xyz in task.blocks().items()})
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"episode": json.loads(episode.line()), "moves": moves, "states": states,
                               "satisfied": task.satisfied}, indent=1))
    print(OUT, len(moves), "moves,", task.satisfied, "of", task.total, "satisfied")
