"""The disturbance limit: a steady push on the vehicle in each phase of a flight, growing until
the flight no longer holds it; what happens beyond.

    python benchmarks/bench_disturbance.py [--forces 0,2,...] [--json FILE]

A small mission (fold the arm, take off to 1.5 m, hover 8 s, fly 1.5 m along -x, away from
the table, land) flies on the sim's default world, seed 0. For each force F (newtons, along
-x, the fault matrix's direction) and each phase (``hover``, ``goto``, ``land``) the sim's
``external_force`` fault pushes from 1 s into that phase (its time in the nominal run) to the
end of the run. Each cell reports:

* ``outcome`` of the pushed phase's behavior (``done`` / ``reached``, ``diverged``, ...), the
  run's final state and whether the last resort had to land it;
* ``max_error_m``: the largest horizontal tracking error (``flight.error.x``) while pushed,
  before the phase ended;
* ``max_tilt_deg`` and ``touchdown_m_s`` (a crash: past 45 degrees, or down faster than 1 m/s).

A phase *holds* F when its behavior ends as it does unpushed (its own ``max_error``, 0.5 m
for hover and goto, 1 m for land, was not exceeded) and nothing crashes; the limit printed is
the largest F every phase holds, as a fraction of the vehicle's weight. Beyond it, a cell
should report ``diverged`` (early: the flight's ``overwhelmed``) and land safely, never
crash. Every figure comes from this run.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from missionlang.adapters.sim import DEFAULT_WORLD, SimAdapter
from missionlang.compiler import compile_text
from missionlang.faults import Fault
from missionlang.runner import run_mission

MISSION = """\
missionlang: 1
name: disturbance_probe
adapter: sim
initial: folding
safe_state: coming_down
states:
  folding:
    behavior: arm
    with: {action: fold}
    transitions:
      - {outcome: done, to: climbing}
      - {outcome: unpowered, to: failed}
      - {outcome: unreachable, to: failed}
      - {outcome: timed_out, to: failed}
  climbing:
    behavior: takeoff
    with: {height: 1.5 m}
    transitions:
      - {outcome: done, to: holding}
      - {outcome: manual, to: failed}
      - {outcome: not_armed, to: failed}
      - {outcome: diverged, to: coming_down}
  holding:
    behavior: hover
    with: {duration: 8 s}
    transitions:
      - {outcome: done, to: moving}
      - {outcome: diverged, to: coming_down}
  moving:
    behavior: goto
    with: {x: -1.5 m, relative: true}
    transitions:
      - {outcome: reached, to: coming_down}
      - {outcome: diverged, to: coming_down}
  coming_down:
    behavior: land
    transitions:
      - {outcome: done, to: down}
      - {outcome: manual, to: failed}
      - {outcome: not_disarmed, to: failed}
      - {outcome: diverged, to: failed}
      - {outcome: tipped, to: failed}
  down: {final: success}
  failed: {final: failure}
"""
PHASES = {"hover": "holding", "goto": "moving", "land": "coming_down"}
NOMINAL = {"holding": "done", "moving": "reached", "coming_down": "done"}
FORCES_N = (0.0, 2.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0, 15.0)
UNTIL_S = 120.0


def _mission() -> Any:
    result = compile_text(MISSION, name="disturbance_probe.yaml")
    assert result.mission is not None, result.diagnostics
    return result.mission


def _run(push: Fault | None) -> tuple[Any, dict[str, float], list[tuple[float, str, float]]]:
    mission = _mission()
    adapter = SimAdapter(seed=0, world=Path(DEFAULT_WORLD), rate_hz=mission.rate_hz)
    if push is not None:
        adapter.schedule_faults([push])
    worst = {"tilt": 0.0, "impact": 0.0}
    trace: list[tuple[float, str, float]] = []
    high = [False]

    def on_tick(t: float, state: str, s: Mapping[str, Any]) -> None:
        pitch = s.get("pose.pitch")
        if isinstance(pitch, float) and math.isfinite(pitch):
            worst["tilt"] = max(worst["tilt"], abs(pitch))
        z, vz = s.get("pose.z"), s.get("velocity.z")
        if isinstance(z, float) and isinstance(vz, float):
            if z > 0.45:
                high[0] = True
            elif z < 0.34 and high[0]:
                worst["impact"] = max(worst["impact"], -vz)
                high[0] = False
        trace.append((t, state, float(s.get("flight.error.x", 0.0) or 0.0)))

    summary = run_mission(mission, adapter, until_s=UNTIL_S, telemetry_hz=0.0,
                          on_tick=on_tick)
    return summary, worst, trace


def _entered(summary: Any, state: str) -> float | None:
    for tr in summary.transitions:
        if tr["to"] == state:
            return float(tr["t"])
    return None


def _outcome(summary: Any, state: str) -> str | None:
    """The outcome that ended the first visit of ``state`` (None: never left by one)."""
    mission = _mission()
    for tr in summary.transitions:
        if tr["from"] == state:
            if tr["trigger"] != "outcome":
                return tr["trigger"]
            index = int(tr["transition"].split("#")[1])
            return mission.states[state].transitions[index].outcome
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forces", default=",".join(f"{f:g}" for f in FORCES_N))
    parser.add_argument("--json", dest="json_file")
    args = parser.parse_args()
    forces = [float(f) for f in args.forces.split(",")]
    started = time.perf_counter()
    nominal, _, _ = _run(None)
    starts = {phase: _entered(nominal, state) for phase, state in PHASES.items()}
    mass = SimAdapter(seed=0, world=Path(DEFAULT_WORLD)).vehicle.config.mass_kg
    weight_n = mass * 9.81
    cells: list[dict[str, Any]] = []
    for force in forces:
        for phase, state in PHASES.items():
            t0 = starts[phase]
            assert t0 is not None, phase
            at = t0 + 1.0
            push = Fault("external_force", at, UNTIL_S + 60.0, {"x": -force}) if force else None
            summary, worst, trace = _run(push)
            end = next((tr["t"] for tr in summary.transitions
                        if tr["from"] == state and tr["t"] >= at), summary.sim_time_s)
            error = max((abs(e) for t, s, e in trace if at <= t <= end and s == state),
                        default=0.0)
            outcome = _outcome(summary, state)
            crash = worst["tilt"] > math.radians(45.0) or worst["impact"] > 1.0
            holds = outcome == NOMINAL[state] and not crash
            cells.append({
                "force_n": force, "phase": phase, "outcome": outcome, "holds": holds,
                "final_state": summary.final_state, "ended_by": summary.ended_by,
                "last_resort": (None if summary.last_resort is None
                                else summary.last_resort["result"]),
                "max_error_m": round(error, 4), "crash": crash,
                "max_tilt_deg": round(math.degrees(worst["tilt"]), 2),
                "touchdown_m_s": round(worst["impact"], 3),
                "left_phase_after_s": round(end - at, 2)})
    limit = 0.0
    for force in forces:
        if all(c["holds"] for c in cells if c["force_n"] == force):
            limit = force
        else:
            break
    print(f"push along -x on the sim's default vehicle ({mass:g} kg, weight {weight_n:.1f} N), "
          "seed 0; held: the phase ends as unpushed, no crash; err: the peak |flight.error.x|")
    print(f"{'force N':>8} {'% weight':>8} | " + " | ".join(
        f"{p:<34}" for p in PHASES))
    for force in forces:
        row = []
        for phase in PHASES:
            c = next(c for c in cells if c["force_n"] == force and c["phase"] == phase)
            mark = "held" if c["holds"] else ("CRASH" if c["crash"] else "not held")
            row.append(f"{mark:<8} {c['outcome'] or '-':<9} err {c['max_error_m']:.2f} m "
                       f"{c['final_state'][:6]:<6}")
        print(f"{force:8g} {100 * force / weight_n:8.1f} | " + " | ".join(f"{r:<34}" for r in row))
    crashes = sum(c["crash"] for c in cells)
    rescued = sum(c["last_resort"] is not None for c in cells)
    print(f"the last resort landed {rescued} of {len(cells)} runs (results: "
          f"{sorted({c['last_resort'] for c in cells if c['last_resort']})})")
    print(f"limit: {limit:g} N held in every phase ({100 * limit / weight_n:.1f} % of the weight); "
          f"crashes: {crashes} of {len(cells)} cells; {time.perf_counter() - started:.1f} s")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps({
            "machine": {"platform": platform.platform(), "python": platform.python_version(),
                        "processor": platform.processor() or platform.machine()},
            "mass_kg": mass, "weight_n": weight_n, "limit_n": limit,
            "limit_fraction_of_weight": limit / weight_n, "crashes": crashes,
            "last_resort_runs": rescued,
            "cells": cells}, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
