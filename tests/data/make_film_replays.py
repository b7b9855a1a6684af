"""Regenerates tests/data/film_replay/*.npz: FILM planner_inputs sequences of two valid_unseen
subgoals (partial observability) with the film_fmm backend's answers.

    python tests/data/make_film_replays.py
"""

from pathlib import Path

from adapters.alfred.data import AlfredDataError, iter_trajectories
from adapters.alfred.episodes import EpisodeError, build_episodes
from adapters.alfred.play import episode_info
from adapters.alfred.world import AlfredNavWorld
from adapters.film.fmm_backend import FILMFMM
from adapters.film.recording import save_recording

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "tests" / "data" / "film_replay"

if __name__ == "__main__":
    world = AlfredNavWorld()
    traj = next(t for t in iter_trajectories("valid_unseen", limit=1) if not isinstance(t, AlfredDataError))
    episodes = [e for e in build_episodes(traj) if not isinstance(e, EpisodeError) and e.ann == 0]
    for ep in episodes:
        ep.max_steps = 40
        record: list = []
        task, _ = world.play(FILMFMM(), ep, record=record)
        info = episode_info(ep, task.scene.object_types())
        path = save_recording(OUT / f"subgoal{ep.subgoal}.npz", info, [i for i, _ in record], [a for _, a in record])
        print(path, len(record), "steps", "success" if task.success else "failure", path.stat().st_size, "bytes")
