"""Simulation speed: the real-time factor of the ``sim`` adapter flying a hover-and-waypoint
flight, against the bare pymunk step of the same world, in one process on one core.

    python benchmarks/bench_sim.py [--reps 7] [--json FILE] [--no-pin]

Keys written with --json: ``rtf_analytic`` (simulated seconds per wall second of the whole
adapter: 1 kHz physics with the autopilot, the IMU, both estimators, the acceleration
controller at 50 Hz on position setpoints and the analytic camera at its 10 Hz frame rate;
target >= 100), ``rtf_pymunk_floor`` (only ``space.step`` of the same world, built the same
way, for the same simulated time: what pymunk alone costs), each the median with a matching
``*_p90`` (the p90 of the wall time, i.e. the slow end), ``rtf_rendered`` (null: the rendered
camera is not wired into the adapter yet), the flight's final tracking error and the conditions.

The flight: 20 s at 50 Hz from the table_shelf start pose: hover for 2 s, then position
setpoints (1.0, 0, 2.0) m, (0.0, 0, 1.5) m and (0.5, 0, 1.8) m at 2, 8 and 14 s. The adapter
is built before the clock starts; the loop is the runner's (observe, then command). The
garbage collector is off while a flight is timed.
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

from missionlang.adapters.sim import SimAdapter

RATE_HZ = 50.0
FLIGHT_S = 20.0
WAYPOINTS: dict[int, dict[str, Any]] = {
    round(2.0 * RATE_HZ): {"position_setpoint": [1.0, 0.0, 2.0]},
    round(8.0 * RATE_HZ): {"position_setpoint": [0.0, 0.0, 1.5]},
    round(14.0 * RATE_HZ): {"position_setpoint": [0.5, 0.0, 1.8]},
}
TARGET_RTF = 100.0


def _pin_to_one_core() -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return f"pinned to CPU {cpu}"


def fly(seed: int = 0) -> tuple[float, float]:
    """Wall seconds of one flight and its final tracking error (m)."""
    adapter = SimAdapter(seed=seed, rate_hz=RATE_HZ)
    ticks = round(FLIGHT_S * RATE_HZ)
    empty: dict[str, Any] = {}
    obs: Any = None
    gc.disable()
    try:
        start = time.perf_counter()
        for k in range(ticks + 1):
            t = k / RATE_HZ
            obs = adapter.observe(t)
            adapter.command(t, WAYPOINTS.get(k, empty))
        wall = time.perf_counter() - start
    finally:
        gc.enable()
    adapter.close()
    return wall, float(obs["tracking.error"])


def pymunk_floor(seed: int = 0) -> float:
    """Wall seconds of ``space.step`` alone on the same world for the flight's simulated time
    (no autopilot: the vehicle body falls and lands; the packages rest, then sleep)."""
    adapter = SimAdapter(seed=seed, rate_hz=RATE_HZ)
    space, dt = adapter.space, adapter.vehicle.dt_s
    steps = round(FLIGHT_S / dt)
    gc.disable()
    try:
        start = time.perf_counter()
        for _ in range(steps):
            space.step(dt)
        wall = time.perf_counter() - start
    finally:
        gc.enable()
    return wall


def _p90(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=7, help="flights per measure (default 7)")
    parser.add_argument("--json", dest="json_file")
    parser.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    args = parser.parse_args()
    reps = max(3, args.reps)
    pinning = "not pinned (--no-pin)" if args.no_pin else _pin_to_one_core()

    flights, floors, errors = [], [], []
    fly(0)  # warm-up: imports, caches
    for rep in range(reps):  # the two measures take turns
        wall, error = fly(rep)
        flights.append(wall)
        errors.append(error)
        floors.append(pymunk_floor(rep))
    figures: dict[str, Any] = {
        "rtf_analytic": FLIGHT_S / statistics.median(flights),
        "rtf_analytic_p90": FLIGHT_S / _p90(flights),
        "rtf_pymunk_floor": FLIGHT_S / statistics.median(floors),
        "rtf_pymunk_floor_p90": FLIGHT_S / _p90(floors),
        "rtf_rendered": None,
        "rtf_target": TARGET_RTF,
        "final_tracking_error_m": max(errors),
        "flight_s": FLIGHT_S,
        "reps": reps,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinning": pinning,
    }
    print(f"bench_sim: {reps} flights of {FLIGHT_S:g} s simulated, median and p90 real-time "
          f"factor (simulated s per wall s); {pinning}")
    print(f"{'measure':<40} {'median':>9} {'p90':>9}  note")
    rows = [
        ("rtf_analytic (sim adapter, analytic cam)", figures["rtf_analytic"],
         figures["rtf_analytic_p90"], f"target >= {TARGET_RTF:g}"),
        ("rtf_pymunk_floor (space.step only)", figures["rtf_pymunk_floor"],
         figures["rtf_pymunk_floor_p90"], "same world, same time"),
    ]
    for label, median, p90, note in rows:
        print(f"{label:<40} {median:>9.1f} {p90:>9.1f}  {note}")
    print(f"{'rtf_rendered':<40} {'not measured':>19}  rendered camera not in the adapter yet")
    print(f"final tracking error {max(errors) * 100:.1f} cm")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
