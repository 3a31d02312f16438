"""Lint time of a generated 500-state mission (issue 7's measure), median of several runs.

Prints a table; ``--json FILE`` writes ``lint_500_states_s`` (median, seconds; target <= 1 s),
its p90, the number of states and findings, and the conditions. The mission is the one
bench_validate compiles (benchmarks/generate.py): composites of ten, guards with units, retries,
recovery edges, interrupts. The compile is not timed, only ``lint_mission``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.generate import chain_mission  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--states", type=int, default=500)
    parser.add_argument("--json", dest="json_file")
    args = parser.parse_args()

    from missionlang.compiler import compile_text
    from missionlang.lint import lint_mission

    result = compile_text(chain_mission(args.states), name=f"chain_{args.states}.yaml")
    if not result.ok or result.mission is None:
        raise SystemExit(f"the generated mission does not compile: {result.diagnostics[0]}")
    mission = result.mission
    findings = lint_mission(mission)  # warm-up (registry look-ups, imports)
    times = []
    for _ in range(max(3, args.runs)):
        start = time.perf_counter()
        findings = lint_mission(mission)
        times.append(time.perf_counter() - start)
    times.sort()
    figures = {
        "lint_500_states_s": statistics.median(times),
        "lint_500_states_p90_s": times[min(len(times) - 1, round(0.9 * (len(times) - 1)))],
        "states": len(mission.states),
        "transitions": len(mission.transitions()),
        "findings": len(findings),
        "runs": len(times),
        "python": platform.python_version(),
    }
    print(f"bench_lint: {figures['runs']} runs, {figures['states']} states, "
          f"{figures['transitions']} transitions, {figures['findings']} findings")
    print(f"{'measure':<34} {'median':>10} {'p90':>10}  note")
    print(f"{'lint generated mission':<34} {figures['lint_500_states_s'] * 1e3:>8.1f} ms "
          f"{figures['lint_500_states_p90_s'] * 1e3:>8.1f} ms  target <= 1 s")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
