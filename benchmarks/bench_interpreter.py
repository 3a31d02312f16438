"""Interpreter tick cost: the 12-state pick-and-place chain in missionlang, pytransitions,
py_trees and a plain dict table (the floor), side by side in one run, in one process.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_interpreter.py [--reps 9] [--ticks 24000]
        [--cpu N] [--json FILE]

Every system runs THE SAME chain (benchmarks/peers_chain.py: states, guards, the ramp fed to
them) and must visit the same states tick by tick: the traces are compared before timing, and a
mismatch stops the benchmark. Two workloads, each timed as a whole loop of ``--ticks`` ticks:

- ``1 %``: the ramp climbs 0.01 a tick, so each state lasts 100 ticks and 1 % of ticks transition;
- ``every tick``: the ramp climbs 1.0 a tick, so every tick transitions (a second workload, not
  a timing of the transitioning ticks of the first: a per-tick timer would cost as much as the
  floor's whole tick).

Each repetition runs every system once on each workload, interleaved, in an order rotated per
repetition, so load on the machine hits them alike; each run starts from a reset system
(missionlang: a fresh ``Interpreter(mission)`` and ``start``) outside the timing. Figures are
µs per tick: median and p90 over the repetitions. They include the driver loop that writes
``signals["progress"]`` each tick (the same for every system; shown alone as its own row).

Keys written with --json: ours_us_per_tick, transitions_us_per_tick, py_trees_us_per_tick,
table_us_per_tick, ratio_vs_transitions, ratio_vs_table (ours / peer, medians), the same six with
suffix _transitioning (the every-tick workload), p90 figures (``*_p90_us_per_tick*``), the
extra py_trees structures, the driver loop, versions and the conditions. Without
``missionlang.interpreter`` the ours_* and ratio_* keys are null and the table says
"not available".
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

# One thread for any BLAS the peers or missionlang might load (none of them is expected to).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks import peers_chain as chain  # noqa: E402

# The chain as a real mission. State k leaves when progress >= k + 1, the last one when the ramp
# wraps (peers_chain.py says why not `progress >= 1.0` everywhere: eventless transitions chain).
MISSION_TEXT = """\
missionlang: 1
name: pick_place_chain
description: The benchmark chain; 'progress' is a ramp the benchmark driver writes each tick.
rate: 50 Hz
initial: landed
states:
  landed:
    transitions:
      - when: progress >= 1.0
        to: arm_folding
  arm_folding:
    transitions:
      - when: progress >= 2.0
        to: taking_off
  taking_off:
    transitions:
      - when: progress >= 3.0
        to: hovering
  hovering:
    transitions:
      - when: progress >= 4.0
        to: waiting_for_pick
  waiting_for_pick:
    transitions:
      - when: progress >= 5.0
        to: pre_pick
  pre_pick:
    transitions:
      - when: progress >= 6.0
        to: pick
  pick:
    transitions:
      - when: progress >= 7.0
        to: post_pick
  post_pick:
    transitions:
      - when: progress >= 8.0
        to: pre_place
  pre_place:
    transitions:
      - when: progress >= 9.0
        to: place
  place:
    transitions:
      - when: progress >= 10.0
        to: post_place
  post_place:
    transitions:
      - when: progress >= 11.0
        to: landing
  landing:
    transitions:
      - when: progress < 1.0
        to: landed
"""
RATE_HZ = 50.0
TARGET_VS_TRANSITIONS = 0.5
TARGET_VS_TABLE = 5.0

# Where the active state is read for the trace check: ``Interpreter.leaf`` (and the ``leaf`` of
# the TickResult that ``tick`` returns); the other names keep the check working if the API moves.
# A value may be a state name or the active configuration (outermost first).
_STATE_ATTRS = ("leaf", "active", "active_state", "state", "current_state", "configuration")


class NotAvailable(Exception):
    """A system that cannot run here (its package is missing)."""


def compile_chain() -> Any:
    """The compiled mission, checked against the peers' chain."""
    from missionlang.compiler import compile_text
    from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue, SignalSpec, SignalType

    catalogue = STANDARD_SIGNALS.merge(SignalCatalogue([
        SignalSpec(chain.SIGNAL, SignalType.FLOAT, "", "benchmark ramp", "adapter")]))
    result = compile_text(MISSION_TEXT, name="pick_place_chain.yaml", signals=catalogue)
    if not result.ok:
        raise SystemExit("the benchmark mission does not compile: "
                         + "; ".join(d.message for d in result.diagnostics))
    mission = result.mission
    assert tuple(mission.top_level) == chain.STATES, mission.top_level
    for name in chain.STATES:
        (transition,) = mission.states[name].transitions
        assert transition.target == chain.NEXT[name], (name, transition.target)
        assert transition.guard.text == chain.guard_text(name), transition.guard.text
    return mission


class MissionlangChain:
    """missionlang: ``Interpreter(mission)``, ``start(t, signals)`` once, ``tick(t, signals)``."""

    name = "missionlang Interpreter"
    key = "ours"

    def __init__(self, signals: chain.Signals) -> None:
        self.version = _dist_version("missionlang") or "?"
        self.signals = signals
        self.mission = compile_chain()
        try:
            from missionlang.interpreter import Interpreter
        except ImportError as error:
            raise NotAvailable(f"missionlang.interpreter: {error}") from error
        self._interpreter_class = Interpreter
        self.last_step: Any = None
        self.reset()

    def reset(self) -> None:
        self.signals[chain.SIGNAL] = 0.0
        self.interp = self._interpreter_class(self.mission)
        self.last_step = self.interp.start(0.0, self.signals)

    def run(self, values: Sequence[float], times: Sequence[float]) -> None:
        signals, tick = self.signals, self.interp.tick
        for t, v in zip(times, values, strict=True):
            signals[chain.SIGNAL] = v
            tick(t, signals)

    def active_state(self) -> str | None:
        """The active state's name, read from the interpreter or its last step record."""
        for holder in (self.interp, self.last_step):
            for attr in _STATE_ATTRS:
                value = getattr(holder, attr, None)
                if callable(value) and not isinstance(value, type):
                    try:
                        value = value()
                    except TypeError:
                        continue
                if isinstance(value, str) and value in chain.NEXT:
                    return value
                if isinstance(value, (list, tuple, frozenset, set)):
                    names = [v for v in value if isinstance(v, str) and v in chain.NEXT]
                    if len(names) == 1:
                        return names[0]
        return None

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]:
        out = []
        signals, tick = self.signals, self.interp.tick
        for t, v in zip(times, values, strict=True):
            signals[chain.SIGNAL] = v
            self.last_step = tick(t, signals)
            state = self.active_state()
            if state is None:
                raise NotAvailable(
                    "cannot read the active state from missionlang.interpreter (tried "
                    f"{', '.join(_STATE_ATTRS)} on the Interpreter and on what tick returns)")
            out.append(state)
        return out


class DriverOnly:
    """The driver loop alone: write the signal, tick nothing. Part of every figure."""

    name = "driver loop alone (in every row)"
    key = "driver"
    version = "-"

    def __init__(self, signals: chain.Signals) -> None:
        self.signals = signals

    def reset(self) -> None:
        pass

    def run(self, values: Sequence[float], times: Sequence[float]) -> None:
        signals = self.signals
        for _t, v in zip(times, values, strict=True):
            signals[chain.SIGNAL] = v

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]:
        return chain.expected_trace(values)


def _p90(values: list[float]) -> float:
    return statistics.quantiles(values, n=10)[-1] if len(values) > 1 else values[0]


def _pin(cpu: int | None) -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    allowed = sorted(os.sched_getaffinity(0))
    chosen = allowed[0] if cpu is None else cpu
    os.sched_setaffinity(0, {chosen})
    return f"pinned to CPU {chosen} of {len(allowed)} allowed"


def _verify(systems: dict[str, chain.ChainSystem], workloads: dict[str, tuple[list[float],
            list[float]]]) -> dict[str, str]:
    """Assert every system visits the same states, tick by tick; return the problems of ours."""
    problems: dict[str, str] = {}
    for workload, (values, times) in workloads.items():
        n = 3 * len(chain.STATES) * (100 if workload == "1 %" else 1) + 7
        expected = chain.expected_trace(values[:n])
        before = [chain.INITIAL, *expected[:-1]]
        changes = sum(a != b for a, b in zip(before, expected, strict=True))
        assert changes == (n // 100 if workload == "1 %" else n), (workload, changes)
        for key, system in systems.items():
            system.reset()
            try:
                got = system.trace(values[:n], times[:n])
            except NotAvailable as error:
                problems[key] = str(error)
                continue
            system.reset()
            pairs = enumerate(zip(got, expected, strict=False))
            first = next((i for i, (a, b) in pairs if a != b), None)
            assert got == expected, (
                f"{system.name} does not follow the chain on the {workload} workload: at tick "
                f"{first}, {got[first] if first is not None else '?'} instead of "
                f"{expected[first] if first is not None else '?'}")
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=9, help="repetitions (at least 7)")
    parser.add_argument("--ticks", type=int, default=24_000,
                        help="ticks per timed run (at least 20,000; rounded up to whole cycles)")
    parser.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: first)")
    parser.add_argument("--json", dest="json_file")
    args = parser.parse_args()
    reps = max(7, args.reps)
    cycle = len(chain.STATES) * 100
    ticks = -(-max(20_000, args.ticks) // cycle) * cycle
    pinning = _pin(args.cpu)

    signals: chain.Signals = {chain.SIGNAL: 0.0}
    times = [(i + 1) / RATE_HZ for i in range(ticks)]
    workloads = {"1 %": (chain.ramp(ticks, 100), times),
                 "every tick": (chain.ramp(ticks, 1), times)}

    systems: dict[str, chain.ChainSystem] = {}
    unavailable: dict[str, str] = {}
    try:
        systems["ours"] = MissionlangChain(signals)
    except NotAvailable as error:
        unavailable["ours"] = str(error)
    for system in chain.peers(signals):
        systems[system.key] = system
    for needed, dist in (("transitions", "transitions"), ("py_trees", "py_trees")):
        if needed not in systems:
            unavailable[needed] = f"{dist} is not installed (pip install -e '.[bench]')"
    systems["driver"] = DriverOnly(signals)

    unavailable.update(_verify(systems, workloads))
    for key in unavailable:
        systems.pop(key, None)

    for system in systems.values():  # warm-up: caches, specialisation, first allocations
        system.reset()
        system.run(workloads["1 %"][0][:cycle], times[:cycle])
        system.reset()
        system.run(workloads["every tick"][0][:cycle], times[:cycle])

    per_tick: dict[tuple[str, str], list[float]] = {(k, w): [] for k in systems for w in workloads}
    keys = list(systems)
    for rep in range(reps):
        order = keys[rep % len(keys):] + keys[:rep % len(keys)]
        for workload, (values, wtimes) in workloads.items():
            for key in order:
                system = systems[key]
                system.reset()
                gc.collect()
                start = time.perf_counter_ns()
                system.run(values, wtimes)
                elapsed = time.perf_counter_ns() - start
                per_tick[key, workload].append(elapsed / 1e3 / ticks)

    def med(key: str, workload: str) -> float | None:
        return statistics.median(per_tick[key, workload]) if key in systems else None

    def p90(key: str, workload: str) -> float | None:
        return _p90(per_tick[key, workload]) if key in systems else None

    def ratio(a: float | None, b: float | None) -> float | None:
        return a / b if a is not None and b else None

    figures: dict[str, Any] = {}
    for suffix, workload in (("", "1 %"), ("_transitioning", "every tick")):
        for key in ("ours", "transitions", "py_trees", "table"):
            figures[f"{key}_us_per_tick{suffix}"] = med(key, workload)
        ours = figures[f"ours_us_per_tick{suffix}"]
        figures[f"ratio_vs_transitions{suffix}"] = ratio(
            ours, figures[f"transitions_us_per_tick{suffix}"])
        figures[f"ratio_vs_table{suffix}"] = ratio(ours, figures[f"table_us_per_tick{suffix}"])
    for suffix, workload in (("", "1 %"), ("_transitioning", "every tick")):
        for key in ("ours", "transitions", "py_trees", "table"):
            figures[f"{key}_p90_us_per_tick{suffix}"] = p90(key, workload)
        for key in ("py_trees_selector", "py_trees_tick_once", "driver"):
            figures[f"{key}_us_per_tick{suffix}"] = med(key, workload)
            figures[f"{key}_p90_us_per_tick{suffix}"] = p90(key, workload)
    figures["targets"] = {"ratio_vs_transitions": TARGET_VS_TRANSITIONS,
                          "ratio_vs_table": TARGET_VS_TABLE}
    figures["not_available"] = unavailable
    figures["versions"] = {
        "python": platform.python_version(),
        "missionlang": _dist_version("missionlang"),
        "transitions": _dist_version("transitions"),
        "py_trees": _dist_version("py_trees"),
    }
    figures["python"] = platform.python_version()
    figures["conditions"] = {
        "reps": reps,
        "ticks_per_run": ticks,
        "states": len(chain.STATES),
        "transition_fraction": {"1 %": 0.01, "every tick": 1.0},
        "transitioning_measured_by": "second workload where every tick transitions",
        "figures_include_driver_loop": True,
        "order": "interleaved per repetition, rotated each repetition, one process",
        "cpu": pinning,
        "gc": "enabled; gc.collect() before each timed run",
        "transitions_config": "Machine(auto_transitions=False, send_event=False, queued=False),"
                              " one 'tick' trigger, bound-method conditions",
        "py_trees_config": "indexed: custom composite ticking the active state's "
                           "Sequence[guard, go-to], tree.tick(); guards read a shared dict",
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "env": {"OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")},
    }

    _print_table(figures, systems, unavailable, reps, ticks, pinning)
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


def _dist_version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _print_table(figures: dict[str, Any], systems: dict[str, chain.ChainSystem],
                 unavailable: dict[str, str], reps: int, ticks: int, pinning: str) -> None:
    def us(key: str) -> str:
        value = figures.get(key)
        return f"{value:.3f}" if isinstance(value, float) else "n/a"

    versions = figures["versions"]
    rows: list[tuple[str, str, str, str, str, str]] = []
    labels = [("ours", "missionlang Interpreter"), ("transitions", "pytransitions Machine"),
              ("py_trees", "py_trees (indexed, tree.tick())"),
              ("py_trees_selector", "py_trees (selector, tree.tick())"),
              ("py_trees_tick_once", "py_trees (indexed, root.tick_once())"),
              ("table", "plain dict table (floor)"), ("driver", "driver loop alone")]
    for key, label in labels:
        if key not in systems:
            reason = unavailable.get(key, "not run")
            rows.append((label, "not available", "", "", "", reason))
            continue
        rows.append((label, us(f"{key}_us_per_tick"), us(f"{key}_p90_us_per_tick"),
                     us(f"{key}_us_per_tick_transitioning"),
                     us(f"{key}_p90_us_per_tick_transitioning"), systems[key].version))

    print(f"bench_interpreter: 12-state chain, {reps} reps x {ticks} ticks per system and "
          f"workload, µs per tick, median and p90; Python {versions['python']}, {pinning}, "
          f"OPENBLAS_NUM_THREADS={figures['conditions']['env']['OPENBLAS_NUM_THREADS']}")
    print(f"{'system':<38} {'1 % median':>13} {'p90':>8} {'every-tick':>11} {'p90':>8}  version")
    for label, m1, q1, m2, q2, note in rows:
        print(f"{label:<38} {m1:>13} {q1:>8} {m2:>11} {q2:>8}  {note}")

    def r(key: str) -> str:
        value = figures.get(key)
        return f"{value:.2f}" if isinstance(value, float) else "not available"

    print(f"{'ratio ours / pytransitions':<38} {r('ratio_vs_transitions'):>13} {'':>8} "
          f"{r('ratio_vs_transitions_transitioning'):>11} {'':>8}  "
          f"target <= {TARGET_VS_TRANSITIONS}")
    print(f"{'ratio ours / dict table':<38} {r('ratio_vs_table'):>13} {'':>8} "
          f"{r('ratio_vs_table_transitioning'):>11} {'':>8}  target <= {TARGET_VS_TABLE:g}")
    print("every-tick = a second workload where every tick transitions; figures include the "
          "driver loop; all traces verified equal tick by tick")
    for key, reason in unavailable.items():
        print(f"  {key}: {reason}")


if __name__ == "__main__":
    main()
