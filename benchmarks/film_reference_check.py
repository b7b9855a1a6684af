"""FILM's own planner against the scenarios recorded from FILM's code: the action agreement of
``film_exact`` and of the improved FILM-style ``film_fmm``, step by step and episode by episode.

    python benchmarks/film_reference_check.py
    python benchmarks/film_reference_check.py --scenarios PATH   # another file of the same kind

Each scenario is replayed through its recorded poses with a fresh ``reset()`` (``adapters/film/reference.py``).
Per-scenario figures go to ``benchmarks/results/film-reference.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from compile_bench import RESULTS, invocation, machine

from adapters.film.film_exact import FILMExact
from adapters.film.reference import FILMStyleReplay, read_scenarios, replay

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT / "tests" / "data" / "film_reference" / "film_fmm_sample.jsonl"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=str(DEFAULT))
    args = ap.parse_args()
    scenarios = read_scenarios(args.scenarios)
    out = {"command": invocation(), "machine": machine(), "date": time.strftime("%Y-%m-%d"),
           "scenarios_file": str(Path(args.scenarios).resolve().relative_to(ROOT)) if Path(args.scenarios).resolve()
           .is_relative_to(ROOT) else args.scenarios, "planners": {}}
    for name, make in (("film_exact", FILMExact), ("film_fmm", FILMStyleReplay)):
        per, steps, same, whole = [], 0, 0, 0
        started = time.perf_counter()
        for record in scenarios:
            r = replay(make(), record)
            agree = sum(a == b for a, b in zip(r.actions, r.film_actions))
            steps += len(r.actions)
            same += agree
            whole += r.first_difference is None
            per.append({"seed": r.seed, "steps": len(r.actions), "agree": agree, "first_difference": r.first_difference})
        out["planners"][name] = {"steps": steps, "steps_agreeing_pct": round(100.0 * same / steps, 2),
                                 "episodes_matching": whole, "episodes": len(scenarios),
                                 "ms_per_step": round(1000 * (time.perf_counter() - started) / steps, 2),
                                 "per_scenario": per}
        print(name, {k: v for k, v in out["planners"][name].items() if k != "per_scenario"})
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "film-reference.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
