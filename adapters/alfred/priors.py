"""Builds the FILM slot's room prior (``adapters/film/room_prior.py``) from ALFRED's train split.

    python -m adapters.alfred.priors --out adapters/film/priors/alfred-train.json

Every train-split trajectory's scene counts once (its floor plan with that trajectory's object poses);
the floor plans that ``configs/alfred-nav-pip.yaml`` holds out of training (``world.holdout_floor_plans``)
are left out here too, so that settings chosen on them are chosen on rooms the prior never saw.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from tqdm.auto import tqdm

from adapters.alfred.data import AlfredDataError, floor_plan_of, load_floor_plan, load_trajectory, resolve_root, \
    trajectory_files
from adapters.alfred.scene import SceneMap, build_scene
from adapters.film.room_prior import RoomPrior


def count_neighbours(scene: SceneMap, radius: int, near: dict, total: dict) -> None:
    """Adds one scene's instances: ``total[t]`` instances of t, ``near[t][o]`` of them with an o within
    ``radius`` cells (Chebyshev)."""
    by_type: dict[str, list[tuple[int, int]]] = defaultdict(list)
    for kind, cell in scene.objects:
        by_type[kind].append(cell)
    for kind, cells in by_type.items():
        for r, c in cells:
            total[kind] += 1
            for other, others in by_type.items():
                if other != kind and any(abs(r - r2) <= radius and abs(c - c2) <= radius for r2, c2 in others):
                    near[kind][other] += 1


def build_room_prior(root: str | Path | None = None, radius: int = 2, exclude: set[str] = frozenset(),
                     min_share: float = 0.02, limit: int | None = None) -> RoomPrior:
    near: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    total: dict[str, int] = defaultdict(int)
    root = resolve_root(root)
    files = [f for f in trajectory_files("train", root) if floor_plan_of(f) not in exclude][:limit]
    scenes = 0
    for path in tqdm(files, desc="train scenes", dynamic_ncols=True):
        try:
            traj = load_trajectory(path, "train")
            scene = build_scene(traj, load_floor_plan(traj.floor_plan, root))
        except (AlfredDataError, OSError) as err:
            print(f"skipping {path}: {err}")
            continue
        count_neighbours(scene, radius, near, total)
        scenes += 1
    table = {t: {o: round(k / total[t], 3) for o, k in sorted(row.items()) if k / total[t] >= min_share}
             for t, row in sorted(near.items())}
    return RoomPrior(near={t: row for t, row in table.items() if row}, radius_cells=radius, scenes=scenes,
                     source=f"ALFRED train split, {scenes} trajectories' scenes, without {sorted(exclude)}")


def main() -> None:
    from film_pip.config import load_config

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--alfred-root", default=None)
    p.add_argument("--radius", type=int, default=2, help="25 cm cells")
    p.add_argument("--limit", type=int, default=None, help="only the first N trajectories")
    p.add_argument("--holdout-from", default=str(Path(__file__).resolve().parents[2] / "configs" / "alfred-nav-pip.yaml"),
                   help="a config whose world.holdout_floor_plans stay out")
    args = p.parse_args()
    exclude = set(load_config(args.holdout_from).world.holdout_floor_plans) if args.holdout_from else set()
    prior = build_room_prior(args.alfred_root, args.radius, exclude, limit=args.limit)
    prior.save(args.out)
    print(f"{args.out}: {len(prior.near)} types, {prior.scenes} scenes")


if __name__ == "__main__":
    main()
