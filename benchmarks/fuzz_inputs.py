"""Fuzzed inputs at scale: the properties of tests/test_fuzz_inputs.py on N times its 2,400 inputs.

    python benchmarks/fuzz_inputs.py --scale 42        # 100,800 generated inputs

Random mutations of valid CompILE, Kuka and ALFRED episode lines, of a config and of a recording's
metadata (the test file says what each must do). The count of generated inputs per property comes from
hypothesis' own statistics; a property that fails, or any traceback, counts as a failure. The figures go
to ``benchmarks/results/fuzz-inputs.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from compile_bench import RESULTS, invocation, machine

ROOT = Path(__file__).resolve().parent.parent
TEST = re.compile(r"^\S+::(\w+):$")
PHASE = re.compile(r"- (\d+) passing, (\d+) failing, and (\d+) invalid")


def statistics(out: str) -> dict[str, dict[str, int]]:
    """Per property, hypothesis' passing / failing / invalid test cases summed over its phases."""
    rows: dict[str, dict[str, int]] = {}
    name = None
    for line in out.splitlines():
        test = TEST.match(line.strip())
        if test:
            name = test.group(1)
            rows[name] = {"passing": 0, "failing": 0, "invalid": 0}
        elif name and (phase := PHASE.search(line)):
            for key, value in zip(("passing", "failing", "invalid"), phase.groups()):
                rows[name][key] += int(value)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=int, default=42, help="times the test file's 2,400 inputs")
    args = ap.parse_args()
    started = time.perf_counter()
    env = {**os.environ, "FILM_PIP_FUZZ_SCALE": str(args.scale)}
    proc = subprocess.run([sys.executable, "-m", "pytest", "tests/test_fuzz_inputs.py", "-q", "-p", "no:cacheprovider",
                           "--hypothesis-show-statistics"], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - started
    out = proc.stdout + proc.stderr
    rows = statistics(out)
    result = {"scale": args.scale, "inputs": sum(r["passing"] + r["failing"] for r in rows.values()),
              "failing": sum(r["failing"] for r in rows.values()), "pytest_exit_code": proc.returncode, "properties": rows, "wall_seconds": round(wall, 1),
              "command": invocation(), "machine": machine(), "date": time.strftime("%Y-%m-%d")}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "fuzz-inputs.json").write_text(json.dumps(result, indent=2))
    print(json.dumps({k: v for k, v in result.items() if k != "properties"}, indent=2))
    if proc.returncode:
        print(out[-4000:])
        sys.exit(1)


if __name__ == "__main__":
    main()
