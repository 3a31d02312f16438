"""The kinematic double against the sim: every shipped mission flown on both, its final state
and its wall time, in one process on one core.

    python benchmarks/bench_kinematic.py [--reps 3] [--json FILE] [--no-pin] [--only NAME]

Each mission runs as ``missionlang run`` runs it (the runner's loop on the virtual clock, no
run log, no telemetry): on ``sim`` with the mission's own world when it names the sim, else the
sim's default world, and on ``kinematic`` with that same world file (``--world``). preflight
gets its operator's ``go`` at 5 s, as tests/test_tick_imports.py gives it. The adapter is built
before the clock starts; a first run of each mission on each adapter is a warm-up (imports,
the MPC's compiled functions, caches) and is not counted. The garbage collector is off while a
run is timed.

Keys written with --json (every figure is measured in this run), per mission under
``missions.NAME``:

* ``sim_final_state``, ``kinematic_final_state``, ``same_final_state``, and each run's
  ``sim_time_s`` (mission time);
* ``sim_wall_s``, ``kinematic_wall_s``: the median wall time of a whole run (interpreter,
  behaviors and adapter), with ``*_spread`` ([fastest, slowest] rep) and ``*_cpu_s`` (this
  process's CPU time, less disturbed by other jobs on a shared machine);
* ``speedup``: sim wall over kinematic wall (medians);
* ``sim_adapter_s``, ``kinematic_adapter_s``: the median time inside the adapter's
  ``observe`` and ``command`` alone (the rest of a run is the mission's own cost, the same on
  both adapters), and ``kinematic_rtf``: mission seconds per wall second on the kinematic.

and the totals over all missions (``total_*``) and the conditions. Timings on a shared machine
are noisy: read the spread and the CPU times.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.sim import DEFAULT_WORLD, SimAdapter
from missionlang.compiler import compile_file
from missionlang.runner import ScheduledEvent, run_mission

REPO = Path(__file__).resolve().parent.parent
MISSIONS = sorted((REPO / "missions").glob("*.yaml"))
EVENTS = {"preflight": [ScheduledEvent(5.0, "go")]}


def _pin_to_one_core() -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return f"pinned to CPU {cpu}"


def fly(path: Path, adapter_name: str, seed: int = 0) -> dict[str, Any]:
    """One run of ``path`` on ``adapter_name``: its final state, mission time, wall and CPU
    seconds, and the seconds spent inside the adapter's observe and command."""
    mission = compile_file(path).mission
    assert mission is not None, path
    world = (Path(mission.world) if mission.world is not None and mission.adapter == "sim"
             else Path(DEFAULT_WORLD))
    cls: Any = SimAdapter if adapter_name == "sim" else KinematicAdapter
    adapter = cls(seed=seed, world=world, rate_hz=mission.rate_hz)
    spent = [0.0]
    clock = time.perf_counter
    observe, command = adapter.observe, adapter.command

    def timed_observe(t: float) -> Any:
        start = clock()
        try:
            return observe(t)
        finally:
            spent[0] += clock() - start

    def timed_command(t: float, commands: Any) -> None:
        start = clock()
        try:
            command(t, commands)
        finally:
            spent[0] += clock() - start

    adapter.observe = timed_observe
    adapter.command = timed_command
    gc.disable()
    try:
        cpu_start = time.process_time()
        start = clock()
        summary = run_mission(mission, adapter, seed=seed, telemetry_hz=0.0,
                              events_script=EVENTS.get(path.stem))
        wall = clock() - start
        cpu = time.process_time() - cpu_start
    finally:
        gc.enable()
    return {"final_state": summary.final_state, "outcome": summary.outcome.value,
            "sim_time_s": summary.sim_time_s, "wall_s": wall, "cpu_s": cpu,
            "adapter_s": spent[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=3, help="runs per mission and adapter")
    parser.add_argument("--json", dest="json_file")
    parser.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="only this mission (repeatable)")
    args = parser.parse_args()
    reps = max(1, args.reps)
    pinning = "not pinned (--no-pin)" if args.no_pin else _pin_to_one_core()
    paths = [p for p in MISSIONS if not args.only or p.stem in args.only]
    results: dict[str, Any] = {}
    for path in paths:
        runs: dict[str, list[dict[str, Any]]] = {"sim": [], "kinematic": []}
        for name in runs:
            fly(path, name)  # warm-up
        for _ in range(reps):  # the adapters take turns, so drifts in load hit both
            for name in runs:
                runs[name].append(fly(path, name))
        row: dict[str, Any] = {}
        for name, rs in runs.items():
            walls = [r["wall_s"] for r in rs]
            row[f"{name}_final_state"] = rs[0]["final_state"]
            row[f"{name}_outcome"] = rs[0]["outcome"]
            row[f"{name}_sim_time_s"] = rs[0]["sim_time_s"]
            row[f"{name}_wall_s"] = statistics.median(walls)
            row[f"{name}_wall_spread"] = [min(walls), max(walls)]
            row[f"{name}_cpu_s"] = statistics.median(r["cpu_s"] for r in rs)
            row[f"{name}_adapter_s"] = statistics.median(r["adapter_s"] for r in rs)
        row["same_final_state"] = row["sim_final_state"] == row["kinematic_final_state"]
        row["speedup"] = row["sim_wall_s"] / row["kinematic_wall_s"]
        row["adapter_speedup"] = row["sim_adapter_s"] / row["kinematic_adapter_s"]
        row["kinematic_rtf"] = row["kinematic_sim_time_s"] / row["kinematic_wall_s"]
        results[path.stem] = row
    totals = {f"total_{k}": sum(r[k] for r in results.values())
              for k in ("sim_wall_s", "kinematic_wall_s", "sim_adapter_s",
                        "kinematic_adapter_s", "kinematic_sim_time_s")}
    figures: dict[str, Any] = {
        "missions": results, **totals,
        "total_speedup": totals["total_sim_wall_s"] / totals["total_kinematic_wall_s"],
        "all_same_final_state": all(r["same_final_state"] for r in results.values()),
        "reps": reps, "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "pinning": pinning,
    }
    print(f"bench_kinematic: each shipped mission on sim and on kinematic, median of {reps} "
          f"runs (wall s; adapter s = inside observe and command); {pinning}")
    print(f"{'mission':<24} {'final state: sim / kinematic':<38} {'mission s':>9} "
          f"{'sim wall':>9} {'kin wall':>9} {'x':>6} {'sim adp':>8} {'kin adp':>8} {'x':>6}")
    for name, r in results.items():
        states = f"{r['sim_final_state']} / {r['kinematic_final_state']}" \
            + ("" if r["same_final_state"] else "  (differ)")
        print(f"{name:<24} {states:<38} {r['sim_sim_time_s']:9.1f} {r['sim_wall_s']:9.2f} "
              f"{r['kinematic_wall_s']:9.3f} {r['speedup']:6.1f} {r['sim_adapter_s']:8.2f} "
              f"{r['kinematic_adapter_s']:8.3f} {r['adapter_speedup']:6.1f}")
    print(f"{'total':<24} {'':<38} {totals['total_kinematic_sim_time_s']:9.1f} "
          f"{totals['total_sim_wall_s']:9.2f} {totals['total_kinematic_wall_s']:9.3f} "
          f"{figures['total_speedup']:6.1f} {totals['total_sim_adapter_s']:8.2f} "
          f"{totals['total_kinematic_adapter_s']:8.3f} "
          f"{totals['total_sim_adapter_s'] / totals['total_kinematic_adapter_s']:6.1f}")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
