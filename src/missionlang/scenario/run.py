"""Running a scenario: the mission on the virtual clock, tick by tick on an adapter, with the
timeline applied as it comes due, and a :class:`Record` of everything the expectations judge."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from missionlang.adapters.base import truth_for
from missionlang.estimation.health import HealthMonitor
from missionlang.interpreter import Fault as PluginFault
from missionlang.interpreter import Interpreter, TickResult
from missionlang.scenario.judge import judge
from missionlang.scenario.model import Scenario, ScenarioResult, Step, TimeRef

_EPS = 1e-9


@dataclass
class Record:
    """What a run did, in time order: every entry and exit (S23), the configuration after each
    change, dropped events, plugin faults, the commands expectations ask about, the values of
    bounded signals, and when the mission finished."""

    entries: dict[str, list[float]] = field(default_factory=dict)
    exits: dict[str, list[float]] = field(default_factory=dict)
    order: list[tuple[float, str]] = field(default_factory=list)
    configs: list[tuple[float, frozenset[str]]] = field(default_factory=list)
    unhandled: list[tuple[float, str]] = field(default_factory=list)
    faults: list[PluginFault] = field(default_factory=list)
    commands: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)
    samples: dict[int, list[tuple[float, float]]] = field(default_factory=dict)
    finished_at: float | None = None
    end_s: float = 0.0

    def resolve(self, ref: TimeRef) -> float | None:
        """The time ``ref`` names, or None while (or if) its entry has not happened."""
        if ref.state is None:
            return ref.plus_s
        times = (self.entries if ref.edge == "entered" else self.exits).get(ref.state, [])
        if len(times) < ref.entry:
            return None
        return times[ref.entry - 1] + ref.plus_s

    def take(self, result: TickResult, t: float, watched: Mapping[int, str],
             table: Mapping[str, Any]) -> None:
        """The tick's records; the commands are the mission's (one the adapter did not take
        is also a 'command' fault)."""
        for is_entry, name in result.moves:
            (self.entries if is_entry else self.exits).setdefault(name, []).append(t)
            if is_entry:
                self.order.append((t, name))
        if result.moves:
            self.configs.append((t, frozenset(result.active)))
        self.unhandled.extend((t, e) for e in result.unhandled_events)
        self.faults.extend(result.faults)
        for key, value in result.commands.items():
            if key in self.commands:
                self.commands[key].append((t, value))
        for i, name in watched.items():
            value = table.get(name)
            if value is None or isinstance(value, (str, tuple, list, dict)):
                continue  # not a number (a list of points, None): not bounded
            try:
                self.samples.setdefault(i, []).append((t, float(value)))
            except (TypeError, ValueError):
                continue
        if result.finished is not None and self.finished_at is None:
            self.finished_at = t


@dataclass
class _Pending:
    step: Step
    due: float | None = None  # its resolved time, once known


def run_scenario(scenario: Scenario) -> ScenarioResult:
    """Run the mission on the virtual clock and judge every expectation."""
    from missionlang.adapters import DEFAULT_ADAPTER, adapters, mission_world

    mission = scenario.mission
    started = time.perf_counter()
    name = scenario.adapter or mission.adapter or DEFAULT_ADAPTER
    adapter_cls = adapters().get(name)
    world = scenario.world
    if world is None:  # the mission's own world, as `missionlang run` flies it
        world = mission_world(mission.world, mission.adapter, name, adapter_cls)
    adapter = adapter_cls(seed=scenario.seed, world=world, rate_hz=mission.rate_hz)
    upfront = [s.fault for s in scenario.timeline
               if s.fault is not None and s.at.absolute and (s.until is None or
                                                              s.until.absolute)]
    if upfront:
        try:
            adapter.schedule_faults(upfront)
        except Exception:
            adapter.close()
            raise
    record = Record()
    for e in scenario.expect:
        if e.kind == "command" and e.command is not None:
            record.commands.setdefault(e.command, [])
    watched = {i: e.signal for i, e in enumerate(scenario.expect)
               if e.kind == "signal" and e.signal is not None}
    interp = Interpreter(mission)
    health = HealthMonitor()
    caps = adapter.capabilities()
    trace: list[tuple[float, str, str, str]] = []
    fired: list[str] = []
    # Signal values over the adapter's: the scenario's baseline, then timeline overrides (an
    # override that ends gives the signal back to the baseline, or to the adapter).
    base: dict[str, Any] = dict(scenario.signals)
    held: dict[str, tuple[Any, TimeRef | None]] = {}
    pending = [_Pending(s, s.at.plus_s if s.at.absolute else None) for s in scenario.timeline]
    forced: list[Step] = []  # injected outcomes waiting for their state's behavior
    unapplied: list[str] = []
    rate = mission.rate_hz
    k = 0
    t = 0.0
    try:
        observed = _observe(adapter, 0.0, base, held, record, health)
        result = interp.start(0.0, observed, initial=scenario.start_in,
                              variables=scenario.variables)
        _send(adapter, 0.0, result, caps, record)
        record.take(result, 0.0, watched, interp.signal_table)
        _collect(trace, fired, result, 0.0)
        finished = result.finished
        while finished is None and t < scenario.until_s - _EPS:
            k += 1
            t = k / rate
            events: list[str] = []
            for p in pending:
                if p.due is None:
                    p.due = record.resolve(p.step.at)
            due = [p for p in pending if p.due is not None and p.due <= t + _EPS]
            for p in due:
                pending.remove(p)
                _apply(p.step, t, events, held, base, forced, adapter, record)
            for step in list(forced):
                assert step.state is not None and step.outcome is not None
                if step.state in interp.active:
                    interp.force_outcome(step.state, step.outcome)
                    forced.remove(step)
            observed = _observe(adapter, t, base, held, record, health)
            result = interp.tick(t, observed, events)
            _send(adapter, t, result, caps, record)
            record.take(result, t, watched, interp.signal_table)
            _collect(trace, fired, result, t)
            finished = result.finished
        interp.stop(t)
        truth = truth_for({s.behavior for s in scenario.mission.states.values()
                           if s.behavior is not None}, adapter.task_truth())
    finally:
        adapter.close()
    record.end_s = t
    end = "the mission ended" if finished is not None else "the run stopped"
    notes: list[str] = []
    for p in pending:
        when = p.step.at.describe()
        why = "" if p.due is not None or p.step.at.absolute else \
            f" ('{p.step.at.state}' was {_times(record, p.step.at)})"
        text = f"line {p.step.line}: the timeline step at {when} never applied: {end} at " \
            f"{t:g} s{why}"
        # A relative step (format 2) that never came is a failure; an absolute one past the
        # end keeps its version-1 meaning (not applied, not a failure) and gets a note.
        (notes if p.step.at.absolute else unapplied).append(text)
    for step in forced:
        unapplied.append(f"line {step.line}: the injected outcome '{step.outcome}' of "
                         f"'{step.state}' never applied: its behavior did not run after "
                         f"{step.at.describe()}")
    outcome = finished.value if finished is not None else "timeout"
    out = ScenarioResult(scenario.name, scenario.file, True, sim_time_s=t,
                         wall_time_s=time.perf_counter() - started, ticks=k,
                         final_state=interp.leaf, outcome=outcome, trace=trace,
                         expectations=len(scenario.expect), fired=fired, truth=truth)
    out.failures.extend(unapplied)
    out.notes.extend(notes)
    for i, e in enumerate(scenario.expect):
        problem = judge(e, i, record, out, interp.active)
        if problem:
            out.failures.append(f"line {e.line}: expected {e.describe()}: {problem}")
    out.passed = not out.failures
    return out


def _times(record: Record, ref: TimeRef) -> str:
    assert ref.state is not None
    n = len((record.entries if ref.edge == "entered" else record.exits).get(ref.state, []))
    return f"never {ref.edge}" if n == 0 else f"{ref.edge} only {n} time{'s' * (n != 1)}"


def _apply(step: Step, t: float, events: list[str], held: dict[str, tuple[Any, TimeRef | None]],
           base: dict[str, Any], forced: list[Step], adapter: Any, record: Record) -> None:
    if step.event is not None:
        events.append(step.event)
    for name, value in (step.values or {}).items():
        if value is None:
            held.pop(name, None)
            base.pop(name, None)
        else:
            held[name] = (value, step.until)
    if step.outcome is not None:
        forced.append(step)
    if step.fault is not None and not (step.at.absolute and (step.until is None
                                                             or step.until.absolute)):
        # relative: scheduled now, at the tick it applies from
        until = record.resolve(step.until) if step.until is not None else None
        adapter.schedule_faults([step.fault.__class__(step.fault.kind, t, until,
                                                      step.fault.args)])


def _send(adapter: Any, t: float, result: TickResult, caps: frozenset[str],
          record: Record) -> None:
    """The tick's commands to the adapter, as ``missionlang run`` sends them: one the adapter
    does not have, or rejects, is a 'command' fault (in the record), the rest are applied."""
    from missionlang.adapters.base import CommandRejected

    commands = result.commands
    if commands and not commands.keys() <= caps:
        for key in commands.keys() - caps:
            record.faults.append(PluginFault(t, result.leaf, "command", f"adapter "
                                             f"'{adapter.name}' has no command '{key}'"))
        commands = {k: v for k, v in commands.items() if k in caps}
    try:
        adapter.command(t, commands)
    except CommandRejected as exc:
        for problem in exc.problems:
            record.faults.append(PluginFault(t, result.leaf, "command", f"adapter "
                                             f"'{adapter.name}' rejected a command: {problem}"))


def _observe(adapter: Any, t: float, base: Mapping[str, Any],
             held: dict[str, tuple[Any, TimeRef | None]], record: Record,
             health: HealthMonitor) -> dict[str, Any]:
    """The adapter's observation with the scenario's given and set values, then the health
    monitor (S25), as the runner's estimator stage has it."""
    observed = dict(adapter.observe(t))
    observed.update(base)
    for name, (value, until) in list(held.items()):
        end = record.resolve(until) if until is not None else None
        if end is not None and t > end + _EPS:
            del held[name]
        else:
            observed[name] = value
    observed.update(health.update(t, observed))
    return observed


def _collect(trace: list[tuple[float, str, str, str]], fired: list[str], result: TickResult,
             t: float) -> None:
    if result.transitions:
        trace.extend((t, tr.source, tr.target, tr.trigger) for tr in result.transitions)
        fired.extend(tr.transition for tr in result.transitions)
