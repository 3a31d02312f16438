"""Scenario tests: a mission on a virtual clock, injected events and signals, expectations.

Owns the scenario file (schemas/scenario.schema.json: loading, validation with line and column,
names checked against the compiled mission), running a scenario tick by tick on an adapter with
the interpreter, and judging its expectations. A scenario runs in simulated time as fast as the
code allows: a minute of mission takes milliseconds.

Imports the loader, schema, compiler, interpreter and adapter registry; must not import the CLI.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from missionlang import ir
from missionlang.compiler import compile_file, display_path
from missionlang.diagnostics import Diagnostic, suggestion_hint
from missionlang.faults import FAULT_KINDS, Fault, fault_problems
from missionlang.interpreter import Interpreter
from missionlang.loader import SourceMap, load_file
from missionlang.schema import load_schema, validate_against
from missionlang.signals import STANDARD_SIGNALS
from missionlang.units import Dim, UnitError, parse_quantity

SCENARIO_SCHEMA_FILE = "scenario.schema.json"
DEFAULT_UNTIL_S = 60.0
_SECOND = Dim(s=1)


def scenario_schema() -> dict[str, Any]:
    return load_schema(SCENARIO_SCHEMA_FILE)


@dataclass(frozen=True)
class Step:
    at_s: float
    event: str | None
    values: Mapping[str, Any] | None
    until_s: float | None
    line: int
    fault: Fault | None = None


@dataclass(frozen=True)
class Expectation:
    kind: str  # entered, never, final, final_state, signal, sequence, active
    line: int
    state: str | None = None
    states: tuple[str, ...] = ()  # a sequence
    count: int | None = None  # with entered: exactly this many entries
    at_s: float | None = None  # with active
    window: tuple[float, float] | None = None
    final: str | None = None
    signal: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    description: str = ""

    def describe(self) -> str:
        span = f" within [{self.window[0]:g} s, {self.window[1]:g} s]" if self.window else ""
        if self.kind == "entered" and self.count is not None:
            return f"state '{self.state}' is entered {self.count} time" \
                f"{'s' * (self.count != 1)}{span}"
        if self.kind == "entered":
            return f"state '{self.state}' is entered{span}"
        if self.kind == "sequence":
            return f"states {' → '.join(self.states)} are entered in this order{span}"
        if self.kind == "active":
            return f"state '{self.state}' is active at {self.at_s:g} s"
        if self.kind == "never":
            return f"state '{self.state}' is never entered{span}"
        if self.kind == "final":
            return f"the mission ends in {self.final}"
        if self.kind == "final_state":
            return f"the mission ends in state '{self.state}'"
        bounds = " and ".join(b for b in (
            f">= {self.minimum:g}" if self.minimum is not None else "",
            f"<= {self.maximum:g}" if self.maximum is not None else "") if b)
        return f"signal '{self.signal}' stays {bounds}{span}"


@dataclass(frozen=True)
class Scenario:
    name: str
    file: str
    mission: ir.Mission
    adapter: str | None
    world: Path | None
    seed: int
    until_s: float
    signals: Mapping[str, Any]
    timeline: tuple[Step, ...]
    expect: tuple[Expectation, ...]


@dataclass
class ScenarioResult:
    name: str
    file: str
    passed: bool
    failures: list[str] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    ticks: int = 0
    final_state: str = ""
    outcome: str = "running"
    trace: list[tuple[float, str, str, str]] = field(default_factory=list)
    expectations: int = 0
    fired: list[str] = field(default_factory=list)  # transition ids, for coverage


# ---------------------------------------------------------------------------------- loading
def load_scenario(path: str | Path) -> tuple[Scenario | None, list[Diagnostic]]:
    """Load, validate and resolve a scenario file; every problem as a diagnostic."""
    p = Path(path)
    loaded = load_file(p, str(path))
    if not loaded.ok:
        return None, loaded.diagnostics
    data, source = loaded.data, loaded.source
    problems = validate_against(scenario_schema(), data, source)
    if problems:
        return None, problems
    assert isinstance(data, dict)
    mission_path = (p.parent / data["mission"]).resolve()
    if not mission_path.is_file():
        return None, [source.diagnostic(("mission",), "ML307", f"mission '{data['mission']}' "
                                        "does not exist", hint="the path is relative to the "
                                        "scenario file")]
    overrides = {k: _override_text(v) for k, v in (data.get("params") or {}).items()}
    compiled = compile_file(mission_path, overrides=overrides,
                            display=display_path(mission_path))
    if not compiled.ok or compiled.mission is None:
        return None, [_locate_override(d, source) for d in compiled.diagnostics]
    mission = compiled.mission
    checker = _Checker(source, mission)
    timeline = tuple(checker.step(i, s) for i, s in enumerate(data.get("timeline") or ()))
    expect = tuple(checker.expectation(i, e) for i, e in enumerate(data["expect"]))
    for name in data.get("signals") or {}:
        checker.signal(name, ("signals", name), key=True)
    until = checker.duration(data.get("until", DEFAULT_UNTIL_S), ("until",))
    world = None
    if "world" in data:
        world = (p.parent / data["world"]).resolve()
        if not world.is_file():
            checker.problems.append(source.diagnostic(("world",), "ML307", f"world file "
                                                      f"'{data['world']}' does not exist"))
    if checker.problems:
        return None, checker.problems
    return Scenario(
        name=data["name"], file=source.file, mission=mission, adapter=data.get("adapter"),
        world=world, seed=int(data.get("seed", 0)), until_s=until or DEFAULT_UNTIL_S,
        signals=dict(data.get("signals") or {}),
        timeline=tuple(sorted(timeline, key=lambda s: s.at_s)), expect=expect,
    ), []


def _locate_override(d: Diagnostic, source: SourceMap) -> Diagnostic:
    """A problem with a param override points at the scenario's 'params' entry."""
    if d.file != "--set":
        return d
    head, _, rest = d.message.partition(": ")
    name = head.removeprefix("--set ").split("=", 1)[0]
    return source.diagnostic(("params", name), d.code, f"param '{name}': {rest or head}",
                             hint=d.hint)


def _override_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


class _Checker:
    """Resolves the names a scenario uses against the compiled mission."""

    def __init__(self, source: SourceMap, mission: ir.Mission):
        self.source = source
        self.mission = mission
        self.problems: list[Diagnostic] = []

    def duration(self, raw: Any, path: tuple[Any, ...]) -> float:
        try:
            q = parse_quantity(raw)
        except UnitError as exc:
            self.problems.append(self.source.diagnostic(path, "ML306", exc.message,
                                                        hint=exc.hint))
            return 0.0
        if q.dim != _SECOND and not (isinstance(raw, (int, float))):
            self.problems.append(self.source.diagnostic(path, "ML306", f"expected a duration, "
                                                        f"got '{raw}'"))
            return 0.0
        return q.value

    def state(self, name: str, path: tuple[Any, ...]) -> str:
        states = self.mission.states
        if name in states:
            return name
        matches = [q for q in states if q.endswith("." + name)]
        if len(matches) == 1:
            return matches[0]
        if matches:
            self.problems.append(self.source.diagnostic(
                path, "ML312", f"'{name}' is ambiguous: it names " +
                ", ".join(f"'{m}'" for m in matches), hint="write the full dotted path"))
        else:
            shorts = {q.rsplit(".", 1)[-1] for q in states} | set(states)
            self.problems.append(self.source.diagnostic(
                path, "ML300", f"mission '{self.mission.name}' has no state '{name}'",
                hint=suggestion_hint(name, shorts, "states")))
        return name

    def signal(self, name: str, path: tuple[Any, ...], key: bool = False,
               readable: bool = False) -> None:
        """A signal the scenario sets (an adapter's), or with ``readable`` one it bounds: also
        a mission variable (var.NAME) or a signal a behavior of the mission publishes."""
        known = set(STANDARD_SIGNALS)
        if readable:
            known |= self.readable()
        if name not in known:
            self.problems.append(self.source.diagnostic(
                path, "ML401", f"unknown signal '{name}'", key=key,
                hint=suggestion_hint(name, known, "signals")))

    def readable(self) -> set[str]:
        from missionlang.registry import behaviors

        out = {f"var.{v}" for v in self.mission.variables}
        registry = behaviors()
        for state in self.mission.states.values():
            if state.behavior is None:
                continue
            try:
                out.update(spec.name for spec in registry.get(state.behavior).publishes)
            except Exception:  # noqa: S112 - the compiler has reported a broken plugin
                continue
        return out

    def step(self, i: int, data: Mapping[str, Any]) -> Step:
        path: tuple[Any, ...] = ("timeline", i)
        at = self.duration(data["at"], (*path, "at"))
        until = self.duration(data["until"], (*path, "until")) if "until" in data else None
        event = data.get("event")
        if event is not None and event not in self.mission.events:
            declared = [e for e in self.mission.events if e != ir.ABORT_EVENT]
            self.problems.append(self.source.diagnostic(
                (*path, "event"), "ML304", f"mission '{self.mission.name}' declares no event "
                f"'{event}'", hint=suggestion_hint(event, declared, "events")))
        values = data.get("set")
        for name in values or {}:
            self.signal(name, (*path, "set", name), key=True)
        fault = self.fault(data, path, at, until) if "fault" in data else None
        return Step(at, event, values, until, self.source.mark(path).line, fault)

    def fault(self, data: Mapping[str, Any], path: tuple[Any, ...], at: float,
              until: float | None) -> Fault | None:
        """The step's fault with its arguments in SI, or None (and ML316) when it is bad."""
        kind_name = data["fault"]
        kind = FAULT_KINDS.get(kind_name)
        if kind is None:
            self.problems.append(self.source.diagnostic(
                (*path, "fault"), "ML316", f"unknown fault '{kind_name}'",
                hint=suggestion_hint(kind_name, FAULT_KINDS, "faults")))
            return None
        args: dict[str, Any] = {}
        ok = True
        for name, raw in (data.get("with") or {}).items():
            spec = kind.args.get(name)
            if spec is None:
                self.problems.append(self.source.diagnostic(
                    (*path, "with", name), "ML316", f"fault '{kind_name}' has no argument "
                    f"'{name}'", key=True,
                    hint=suggestion_hint(name, kind.args, "arguments") if kind.args
                    else f"'{kind_name}' takes no arguments"))
                ok = False
                continue
            if spec.dim is None:
                if isinstance(raw, bool) or not isinstance(raw, int):
                    self.problems.append(self.source.diagnostic(
                        (*path, "with", name), "ML316", f"fault '{kind_name}': '{name}' must "
                        f"be a whole number, got {raw!r}"))
                    ok = False
                else:
                    args[name] = raw
                continue
            try:
                q = parse_quantity(raw)
            except UnitError as exc:
                self.problems.append(self.source.diagnostic((*path, "with", name), "ML306",
                                                            exc.message, hint=exc.hint))
                ok = False
                continue
            if q.dim != spec.dim and not isinstance(raw, (int, float)):
                self.problems.append(self.source.diagnostic(
                    (*path, "with", name), "ML316", f"fault '{kind_name}': '{name}' is "
                    f"in {spec.unit}, got '{raw}'", hint=f"e.g. '{name}: 2 {spec.unit}'"))
                ok = False
                continue
            args[name] = q.value
        if not ok:
            return None
        fault = Fault(kind_name, at, until, args)
        for problem in fault_problems(fault):
            self.problems.append(self.source.diagnostic((*path, "fault"), "ML316", problem))
            ok = False
        return fault if ok else None

    def expectation(self, i: int, data: Mapping[str, Any]) -> Expectation:
        path: tuple[Any, ...] = ("expect", i)
        line = self.source.mark(path).line
        window = None
        if "within" in data:
            lo, hi = (self.duration(v, (*path, "within", j)) for j, v in enumerate(data["within"]))
            window = (lo, hi)
        text = data.get("description", "")
        if "state" in data:
            state = self.state(data["state"], (*path, "state"))
            kind = "never" if data.get("never") else "entered"
            return Expectation(kind, line, state=state, window=window, description=text,
                               count=data.get("count") if kind == "entered" else None)
        if "sequence" in data:
            states = tuple(self.state(n, (*path, "sequence", j))
                           for j, n in enumerate(data["sequence"]))
            return Expectation("sequence", line, states=states, window=window,
                               description=text)
        if "active" in data:
            state = self.state(data["active"], (*path, "active"))
            return Expectation("active", line, state=state,
                               at_s=self.duration(data["at"], (*path, "at")), description=text)
        if "final" in data:
            return Expectation("final", line, final=data["final"], description=text)
        if "final_state" in data:
            state = self.state(data["final_state"], (*path, "final_state"))
            return Expectation("final_state", line, state=state, description=text)
        self.signal(data["signal"], (*path, "signal"), readable=True)
        return Expectation("signal", line, signal=data["signal"], window=window,
                           minimum=data.get("min"), maximum=data.get("max"), description=text)


# ---------------------------------------------------------------------------------- running
def run_scenario(scenario: Scenario) -> ScenarioResult:
    """Run the mission on the virtual clock and judge every expectation."""
    from missionlang.adapters import DEFAULT_ADAPTER, adapters

    mission = scenario.mission
    started = time.perf_counter()
    name = scenario.adapter or mission.adapter or DEFAULT_ADAPTER
    world = scenario.world
    if world is None and mission.world is not None and name == mission.adapter:
        world = Path(mission.world)  # the mission's own world, as `missionlang run` flies it
    adapter = adapters().get(name)(seed=scenario.seed, world=world, rate_hz=mission.rate_hz)
    faults = [step.fault for step in scenario.timeline if step.fault is not None]
    if faults:
        try:
            adapter.schedule_faults(faults)
        except Exception:
            adapter.close()
            raise
    interp = Interpreter(mission)
    entered: dict[str, list[float]] = {}
    order: list[tuple[float, str]] = []  # every entry, in order
    configs: list[tuple[float, frozenset[str]]] = []  # the configuration after each change
    bounds: dict[int, tuple[float, float]] = {}
    trace: list[tuple[float, str, str, str]] = []
    fired: list[str] = []
    # Signal values over the adapter's: the scenario's baseline, then timeline overrides (an
    # override that ends gives the signal back to the baseline, or to the adapter).
    base: dict[str, Any] = dict(scenario.signals)
    held: dict[str, tuple[Any, float | None]] = {}
    pending_steps = list(scenario.timeline)
    rate = mission.rate_hz
    k = 0
    t = 0.0
    try:
        observed = _observe(adapter, 0.0, base, held)
        result = interp.start(0.0, observed)
        # bounds read the tick's whole table: observations, behaviors' signals, var.*
        _watch_signals(scenario.expect, 0.0, interp.signal_table, bounds)
        _record_entries(result.moves, 0.0, entered, order)
        configs.append((0.0, frozenset(result.active)))
        trace.extend((0.0, tr.source, tr.target, tr.trigger) for tr in result.transitions)
        fired.extend(tr.transition for tr in result.transitions)
        finished = result.finished
        while finished is None and t < scenario.until_s - 1e-9:
            k += 1
            t = k / rate
            events: list[str] = []
            while pending_steps and pending_steps[0].at_s <= t + 1e-9:
                step = pending_steps.pop(0)
                if step.event is not None:
                    events.append(step.event)
                for name, value in (step.values or {}).items():
                    if value is None:
                        held.pop(name, None)
                        base.pop(name, None)
                    else:
                        held[name] = (value, step.until_s)
            observed = _observe(adapter, t, base, held)
            result = interp.tick(t, observed, events)
            _watch_signals(scenario.expect, t, interp.signal_table, bounds)
            adapter.command(t, result.commands)
            if result.moves:
                _record_entries(result.moves, t, entered, order)
                configs.append((t, frozenset(result.active)))
            if result.transitions:
                trace.extend((t, tr.source, tr.target, tr.trigger) for tr in result.transitions)
                fired.extend(tr.transition for tr in result.transitions)
            finished = result.finished
        interp.stop(t)
    finally:
        adapter.close()
    outcome = finished.value if finished is not None else "timeout"
    out = ScenarioResult(scenario.name, scenario.file, True, sim_time_s=t,
                         wall_time_s=time.perf_counter() - started, ticks=k,
                         final_state=interp.leaf, outcome=outcome, trace=trace,
                         expectations=len(scenario.expect), fired=fired)
    for i, e in enumerate(scenario.expect):
        problem = _judge(e, i, entered, bounds, out, order, configs)
        if problem:
            out.failures.append(f"line {e.line}: expected {e.describe()}: {problem}")
    out.passed = not out.failures
    return out


def _observe(adapter: Any, t: float, base: Mapping[str, Any],
             held: dict[str, tuple[Any, float | None]]) -> dict[str, Any]:
    observed = dict(adapter.observe(t))
    observed.update(base)
    for name, (value, until) in list(held.items()):
        if until is not None and t > until + 1e-9:
            del held[name]
        else:
            observed[name] = value
    return observed


def _record_entries(moves: Sequence[tuple[bool, str]], t: float,
                    entered: dict[str, list[float]], order: list[tuple[float, str]]) -> None:
    """Every entry of the tick, from the interpreter's ordered entries and exits: a state
    entered and left within one tick (a chain, an outcome at once, a composite passed
    through) counts as entered."""
    for is_entry, name in moves:
        if is_entry:
            entered.setdefault(name, []).append(t)
            order.append((t, name))


def _watch_signals(expect: Sequence[Expectation], t: float, observed: Mapping[str, Any],
                   bounds: dict[int, tuple[float, float]]) -> None:
    for i, e in enumerate(expect):
        if e.kind != "signal" or e.signal is None or e.signal not in observed:
            continue
        if e.window and not (e.window[0] - 1e-9 <= t <= e.window[1] + 1e-9):
            continue
        try:
            value = float(observed[e.signal])
        except (TypeError, ValueError):  # not a number (a list of points, None): not bounded
            continue
        lo, hi = bounds.get(i, (value, value))
        bounds[i] = (min(lo, value), max(hi, value))


def _judge(e: Expectation, i: int, entered: Mapping[str, list[float]],
           bounds: Mapping[int, tuple[float, float]], run: ScenarioResult,
           order: Sequence[tuple[float, str]] = (),
           configs: Sequence[tuple[float, frozenset[str]]] = ()) -> str | None:
    if e.kind == "sequence":
        lo, hi = e.window if e.window else (-math.inf, math.inf)
        names = [name for t, name in order if lo - 1e-9 <= t <= hi + 1e-9]
        k = 0
        for name in names:
            if k < len(e.states) and name == e.states[k]:
                k += 1
        if k == len(e.states):
            return None
        return (f"after {' → '.join(e.states[:k]) or 'the start'}, '{e.states[k]}' was "
                "never entered" + (f" (entered, in order: {', '.join(names[:12])})"
                                   if names else ""))
    if e.kind == "active":
        assert e.at_s is not None
        now = frozenset[str]()
        for t, config in configs:
            if t > e.at_s + 1e-9:
                break
            now = config
        if e.state in now:
            return None
        return f"at {e.at_s:g} s the active states were {', '.join(sorted(now)) or 'none'}"
    if e.kind == "entered" and e.count is not None:
        times = entered.get(e.state or "", [])
        if e.window:
            times = [x for x in times if e.window[0] - 1e-9 <= x <= e.window[1] + 1e-9]
        if len(times) == e.count:
            return None
        shown = ", ".join(f"{x:g} s" for x in times[:8])
        return f"it was entered {len(times)} time{'s' * (len(times) != 1)}" + \
            (f" (at {shown})" if times else "")
    if e.kind in ("entered", "never"):
        times = entered.get(e.state or "", [])
        if e.window:
            lo, hi = e.window
            inside = [x for x in times if lo - 1e-9 <= x <= hi + 1e-9]
        else:
            inside = times
        if e.kind == "entered" and not inside:
            seen = ", ".join(f"{x:g} s" for x in times[:5])
            return f"it was entered at {seen}" if times else "it was never entered"
        if e.kind == "never" and inside:
            return f"it was entered at {inside[0]:g} s"
        return None
    if e.kind == "final":
        if run.outcome != e.final:
            return f"it ended in {run.outcome} (state '{run.final_state}', t = " \
                f"{run.sim_time_s:g} s)"
        return None
    if e.kind == "final_state":
        if run.final_state != e.state:
            return f"it ended in state '{run.final_state}' ({run.outcome})"
        return None
    observed = bounds.get(i)
    if observed is None:
        return "the signal was never observed"
    lo, hi = observed
    if e.minimum is not None and lo < e.minimum:
        return f"it went down to {lo:g}"
    if e.maximum is not None and hi > e.maximum:
        return f"it went up to {hi:g}"
    return None


# ---------------------------------------------------------------------------------- reports
def junit_xml(results: Sequence[ScenarioResult]) -> str:
    import xml.etree.ElementTree as ET

    suite = ET.Element("testsuite", name="missionlang", tests=str(len(results)),
                       failures=str(sum(not r.passed for r in results)),
                       time=f"{sum(r.wall_time_s for r in results):.3f}")
    for r in results:
        case = ET.SubElement(suite, "testcase", classname=Path(r.file).stem, name=r.name,
                             time=f"{r.wall_time_s:.3f}")
        if not r.passed:
            failure = ET.SubElement(case, "failure", message=r.failures[0])
            failure.text = "\n".join(r.failures)
    return ET.tostring(suite, encoding="unicode")


def result_json(r: ScenarioResult) -> dict[str, Any]:
    return {
        "name": r.name, "file": r.file, "passed": r.passed, "failures": r.failures,
        "outcome": r.outcome, "final_state": r.final_state, "sim_time_s": r.sim_time_s,
        "wall_time_s": r.wall_time_s, "ticks": r.ticks, "expectations": r.expectations,
        "transitions": [{"t": t, "from": a, "to": b, "trigger": trig}
                        for t, a, b, trig in r.trace],
    }
