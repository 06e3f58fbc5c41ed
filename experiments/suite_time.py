"""The test suite's wall time: runs the README's test command (``pytest -q -n 2 --dist
worksteal``, or the fast tier with ``--fast``) with ``--durations=0`` and writes
``experiments/results/suite_time/NAME.json``: the wall time, the pass / fail counts, the summed
test time (setup + call + teardown over all tests and both workers), the slowest tests and the
time per test file.

The stamp's scene is the main job's (``default``): the suite runs many. The suite's time
depends on the machine's load: run it with nothing else running and say so.
The JSON records the load average at the start and at the end (1 minute, from os.getloadavg).
A run with a failing test writes ``NAME_failed.json`` (and prints pytest's last lines), so it
never replaces a passing run's result; the exit status is pytest's.

    python experiments/suite_time.py [--name NAME] [--fast] [--top 30]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402

DURATION = re.compile(r"^([0-9.]+)s (call|setup|teardown)\s+(\S+)")
SUMMARY = re.compile(r"(\d+) (passed|failed|errors?|skipped|deselected|xfailed|xpassed)")


def parse(output: str) -> dict:
    """Durations and the summary line of ``pytest --durations=0`` output."""
    rows = []
    for line in output.splitlines():
        m = DURATION.match(line.strip())
        if m:
            rows.append((float(m.group(1)), m.group(2), m.group(3)))
    per_test: dict[str, float] = defaultdict(float)
    per_file: dict[str, float] = defaultdict(float)
    for sec, _, node in rows:
        per_test[node] += sec
        per_file[node.split("::")[0]] += sec
    last = [ln for ln in output.splitlines() if " in " in ln and ("passed" in ln or "failed" in ln)]
    counts = {k: int(n) for n, k in SUMMARY.findall(last[-1])} if last else {}
    return {"counts": counts, "summary_line": last[-1].strip("= ") if last else None,
            "test_time_s": sum(sec for sec, _, _ in rows), "per_test": dict(per_test),
            "per_file": dict(per_file)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--name", default=None, help="result name (default: suite or fast)")
    ap.add_argument("--fast", action="store_true", help='the fast tier (-m "not slow")')
    ap.add_argument("--top", type=int, default=30, help="how many of the slowest tests to keep")
    args = ap.parse_args(argv)
    name = args.name or ("fast" if args.fast else "suite")
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", "2", "--dist", "worksteal",
           "--durations=0", "-p", "no:cacheprovider"] + (["-m", "not slow"] if args.fast else [])
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    out = parse(done.stdout)
    if done.returncode != 0:  # a failed suite's time is kept apart, never over a passing one
        print(done.stdout[-4000:] + done.stderr[-2000:], file=sys.stderr)
        name = f"{name}_failed"
    slowest = sorted(out["per_test"].items(), key=lambda kv: -kv[1])[: args.top]
    files = sorted(out["per_file"].items(), key=lambda kv: -kv[1])
    write_result("suite_time", name, {
        "pytest_command": " ".join(["python"] + cmd[1:]), "returncode": done.returncode,
        "wall_s": wall, "load_average_1min_start": load0, "load_average_1min_end": load1,
        "counts": out["counts"], "summary_line": out["summary_line"],
        "test_time_s": out["test_time_s"],
        "tests_over_50s": sum(1 for _, s in out["per_test"].items() if s >= 50.0),
        "time_in_tests_over_50s": sum(s for s in out["per_test"].values() if s >= 50.0),
        "slowest": [{"test": k, "s": s} for k, s in slowest],
        "per_file": [{"file": k, "s": s} for k, s in files],
        "scene_note": "the suite runs many scenes; the stamp's scene is the main job's "
                      "(`default`) at this commit"}, scene=load_scene("default"))
    return done.returncode


if __name__ == "__main__":
    raise SystemExit(main())
