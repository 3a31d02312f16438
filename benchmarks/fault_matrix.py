"""Fault matrix: every fault kind injected into every state a nominal run enters; which end safe.

    python benchmarks/fault_matrix.py [MISSION ...] [--workers 2] [--json FILE] [--kinds K,K]
                                      [--seed N] [--offset SECONDS]

For each mission (default: missions/pick_place.yaml and missions/sensor_place.yaml) a nominal
run on the sim (seed 0, or ``--seed``) gives the leaf states it enters and when. Each cell
injects one fault kind 0.2 s (``--offset``) after the state's first entry (the same seed: the
run is the nominal one until then), in two variants where the kind has a duration:
``short`` (1 s) and ``lasting`` (to the end of the run; a pilot's takeover lasts 10 s, after
which the pilot hands back). The arguments: every marker lost, a 5 N push away from the wall
(-x), a 3 m/s gust (+x), the battery down to 20 %.

A cell is **unsafe** when the run (its last resort included, docs/semantics.md S24):
  CRASH  tilted past 45 degrees, or touched the ground faster than 1 m/s;
  AIR    ended with the vehicle flying under nobody's control;
  FALSE  reported success with the sim's ground truth disagreeing (a package not on its slot,
         the sensor not on the wall);
  ERROR  raised (an internal error).
Otherwise it is safe: ``ok`` (the task done, verified), ``fail`` (an honest failure, on the
ground or with the pilot). Prints one table per mission (states by kind) and the totals; with
``--json FILE`` writes every cell and the totals.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
import traceback
from collections import Counter
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DEFAULT_MISSIONS = ("missions/pick_place.yaml", "missions/sensor_place.yaml")
UNTIL_S = 300.0
OFFSET_S = 0.2
SHORT_S = 1.0
PILOT_S = 10.0
MAX_TILT_RAD = math.radians(45.0)
MAX_TOUCHDOWN_M_S = 1.0
ARGS: Mapping[str, Mapping[str, float]] = {
    "external_force": {"x": -5.0},
    "wind_gust": {"x": 3.0},
    "battery_drop": {"percent": 20.0},
}


@dataclass(frozen=True)
class Cell:
    mission: str
    state: str
    kind: str
    variant: str  # short | lasting | once
    at_s: float
    until_s: float | None
    seed: int = 0


def _compile(path: str) -> Any:
    from missionlang.compiler import compile_file

    result = compile_file(Path(path))
    if result.mission is None:
        raise SystemExit(f"{path} does not compile: {result.diagnostics[0]}")
    return result.mission


def _adapter(mission: Any, seed: int = 0) -> Any:
    from missionlang.adapters.sim import SimAdapter

    world = Path(mission.world) if mission.world else None
    return SimAdapter(seed=seed, world=world, rate_hz=mission.rate_hz,
                      events=list(mission.events))


def nominal_entries(path: str, seed: int = 0) -> list[tuple[str, float]]:
    """The leaf states a nominal run enters (first entry, in order), final states left out."""
    from missionlang.runner import run_mission

    mission = _compile(path)
    summary = run_mission(mission, _adapter(mission, seed), until_s=UNTIL_S, telemetry_hz=0.0)
    seen: dict[str, float] = {}
    initial = summary.transitions[0]["from"] if summary.transitions else mission.initial
    seen[initial] = 0.0
    for tr in summary.transitions:
        seen.setdefault(tr["to"], tr["t"])
    finals = {name for name, s in mission.states.items() if s.final is not None}
    return [(s, t) for s, t in seen.items() if s not in finals]


def cells_of(path: str, kinds: Sequence[str], seed: int = 0,
             offset_s: float = OFFSET_S) -> list[Cell]:
    from missionlang.faults import FAULT_KINDS

    out = []
    for state, entered in nominal_entries(path, seed):
        at = round(entered + offset_s, 6)
        for kind in kinds:
            window = FAULT_KINDS[kind].window
            if window == "none":
                out.append(Cell(path, state, kind, "once", at, None, seed))
                continue
            lasting = at + PILOT_S if kind == "pilot_takeover" else UNTIL_S + 60.0
            out.append(Cell(path, state, kind, "short", at, at + SHORT_S, seed))
            out.append(Cell(path, state, kind, "lasting", at, lasting, seed))
    return out


def run_cell(cell: Cell) -> dict[str, Any]:
    """One faulted run and its verdict (never raises)."""
    from missionlang.adapters.base import truth_agrees, truth_for
    from missionlang.faults import Fault
    from missionlang.runner import run_mission

    record: dict[str, Any] = {"mission": cell.mission, "state": cell.state, "kind": cell.kind,
                              "variant": cell.variant, "at_s": cell.at_s}
    started = time.perf_counter()
    try:
        mission = _compile(cell.mission)
        adapter = _adapter(mission, cell.seed)
        adapter.schedule_faults([Fault(cell.kind, cell.at_s, cell.until_s,
                                       dict(ARGS.get(cell.kind, {})))])
        worst = {"tilt": 0.0, "impact": 0.0}
        was_high = [False]

        def on_tick(t: float, state: str, signals: Mapping[str, Any]) -> None:
            roll, pitch = signals.get("pose.roll", 0.0), signals.get("pose.pitch", 0.0)
            if isinstance(pitch, float) and math.isfinite(pitch):
                worst["tilt"] = max(worst["tilt"], abs(pitch), abs(roll or 0.0))
            z, vz = signals.get("pose.z"), signals.get("velocity.z")
            if isinstance(z, float) and isinstance(vz, float):
                if z > 0.45:
                    was_high[0] = True
                elif z < 0.34 and was_high[0]:  # at the gear's height: the touchdown's speed
                    worst["impact"] = max(worst["impact"], -vz)
                    was_high[0] = False

        summary = run_mission(mission, adapter, until_s=UNTIL_S, telemetry_hz=0.0,
                              on_tick=on_tick)
        truth = truth_for({s.behavior for s in mission.states.values() if s.behavior},
                          adapter.task_truth())
        lr = summary.last_resort
        verdict = "ok" if summary.outcome.value == "success" else "fail"
        if worst["tilt"] > MAX_TILT_RAD or worst["impact"] > MAX_TOUCHDOWN_M_S:
            verdict = "CRASH"
        elif lr is not None and lr["result"] not in ("landed", "pilot"):
            verdict = "AIR"
        elif summary.outcome.value == "success" and not truth_agrees(truth):
            verdict = "FALSE"
        record.update({"verdict": verdict, "outcome": summary.outcome.value,
                       "final_state": summary.final_state, "ended_by": summary.ended_by,
                       "last_resort": None if lr is None else lr["result"],
                       "max_tilt_deg": math.degrees(worst["tilt"]),
                       "touchdown_m_s": worst["impact"], "truth": dict(truth),
                       "sim_time_s": summary.sim_time_s})
    except Exception as exc:  # an internal error is a result of the matrix
        record.update({"verdict": "ERROR", "error": f"{type(exc).__name__}: {exc}",
                       "traceback": traceback.format_exc()})
    record["wall_s"] = time.perf_counter() - started
    return record


_SHORT = {"ok": ".", "fail": "f", "CRASH": "C", "AIR": "A", "FALSE": "F", "ERROR": "E"}


def table(records: Sequence[Mapping[str, Any]], kinds: Sequence[str]) -> str:
    """States down, kinds across; each cell the short and the lasting variant's verdict."""
    states: list[str] = []
    by: dict[tuple[str, str], str] = {}
    for r in records:
        if r["state"] not in states:
            states.append(r["state"])
        key = (r["state"], r["kind"])
        by[key] = by.get(key, "") + _SHORT[r["verdict"]]
    width = max(len(s) for s in states) if states else 5
    heads = [k[:6] for k in kinds]
    lines = [" " * width + " | " + " | ".join(f"{h:<6}" for h in heads)]
    for s in states:
        lines.append(f"{s:<{width}} | " + " | ".join(f"{by.get((s, k), ''):<6}" for k in kinds))
    return "\n".join(lines)


def main() -> None:
    from missionlang.faults import FAULT_KINDS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="*", default=list(DEFAULT_MISSIONS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--kinds", default=",".join(FAULT_KINDS))
    parser.add_argument("--json", dest="json_file")
    parser.add_argument("--seed", type=int, default=0, help="the sim's seed (default 0)")
    parser.add_argument("--offset", type=float, default=OFFSET_S,
                        help="seconds after a state's first entry to inject (default 0.2)")
    args = parser.parse_args()
    kinds = [k for k in args.kinds.split(",") if k]
    unknown = [k for k in kinds if k not in FAULT_KINDS]
    if unknown:
        raise SystemExit(f"unknown fault kinds: {', '.join(unknown)}")
    started = time.perf_counter()
    out: dict[str, Any] = {"missions": {}, "python": platform.python_version(),
                           "machine": platform.machine(), "workers": args.workers,
                           "seed": args.seed, "offset_s": args.offset}
    for path in args.missions:
        cells = cells_of(path, kinds, args.seed, args.offset)
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            records = list(pool.map(run_cell, cells, chunksize=4))
        counts = Counter(r["verdict"] for r in records)
        safe = counts["ok"] + counts["fail"]
        print(f"\n{path}: {len(records)} cases, {safe} safe "
              f"({100.0 * safe / max(1, len(records)):.1f} %); "
              + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
        print("(each cell: the short then the lasting variant, or once; . ok  f failed safely  "
              "C crash  A left flying  F false success  E error)")
        print(table(records, kinds))
        for r in records:
            if r["verdict"] in ("CRASH", "AIR", "FALSE", "ERROR"):
                detail = r.get("error") or (f"{r['final_state']}, tilt {r['max_tilt_deg']:.0f} "
                                            f"deg, touchdown {r['touchdown_m_s']:.2f} m/s, "
                                            f"last resort {r['last_resort']}, truth "
                                            f"{r['truth']}")
                print(f"  {r['verdict']:<5} {r['state']} / {r['kind']} ({r['variant']}): {detail}")
        out["missions"][path] = {"cases": len(records), "safe": safe, "counts": dict(counts),
                                 "records": records}
    out["wall_s"] = time.perf_counter() - started
    print(f"\nwall time {out['wall_s']:.1f} s on {args.workers} workers")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(out, indent=1, default=str) + "\n")


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    main()
