"""Build tests/data/alfred: a small slice of ALFRED (MIT licence) that the ALFRED tests read when the
full data is not beside the checkout.

    python tests/data/make_alfred_fixture.py [--alfred-root DIR]

It keeps the first trajectories of each split in ALFRED's own sorted order (so a test that reads
the first N of a split reads the same ones from the slice as from the full data), the four complete
``full_samples``, the floor-plan files those trajectories stand on, and ALFRED's licence.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from adapters.alfred.data import default_root, floor_plan_of

OUT = Path(__file__).resolve().parent / "alfred"
FIRST = {"train": 6, "valid_seen": 3, "valid_unseen": 4}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--alfred-root", default=None, help="the full ALFRED data (default: the project's default root)")
    root = Path(parser.parse_args().alfred_root or default_root())
    shutil.rmtree(OUT, ignore_errors=True)
    files = []
    for split, n in FIRST.items():
        files += sorted((root / "json_2.1.0" / split).glob("*/*/traj_data.json"))[:n]
    files += sorted((root / "full_samples").glob("*/*/*/traj_data.json"))
    plans = set()
    for f in files:
        dest = OUT / f.relative_to(root)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(f, dest)
        plans.add(floor_plan_of(f))
    (OUT / "layouts").mkdir(parents=True)
    for plan in sorted(plans):
        for layout in sorted((root / "layouts").glob(f"{plan}-*")):
            shutil.copy(layout, OUT / "layouts" / layout.name)
    shutil.copy(root / "LICENSE", OUT / "LICENSE")
    (OUT / "README.md").write_text(
        "# A slice of ALFRED for the tests\n\n"
        "From ALFRED (https://github.com/askforalfred/alfred), json 2.1.0, under its MIT licence (LICENSE).\n"
        f"The first {FIRST['train']} train, {FIRST['valid_seen']} valid_seen and {FIRST['valid_unseen']} "
        "valid_unseen trajectories in ALFRED's sorted order, stripped of the `images` list and the "
        "low actions' `mask` / `bbox` arguments; the four complete trajectories of `full_samples/`; the "
        f"floor-plan files of {', '.join(sorted(plans))} (`layouts/`).\n\n"
        "Rebuild it: `python tests/data/make_alfred_fixture.py --alfred-root DIR`.\n")
    print(f"{OUT}: {len(files)} trajectories, {len(plans)} floor plans")


if __name__ == "__main__":
    main()
