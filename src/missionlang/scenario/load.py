"""Loading a scenario file: schema validation (schemas/scenario.schema.json), then every name
checked against the compiled mission, each problem a located diagnostic."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from missionlang import ir
from missionlang.compiler import compile_file, display_path
from missionlang.diagnostics import Diagnostic, suggestion_hint
from missionlang.faults import FAULT_KINDS, Fault, fault_problems
from missionlang.loader import SourceMap, load_file, path_problem
from missionlang.scenario.model import Expectation, Scenario, Step, TimeRef
from missionlang.schema import load_schema, validate_against
from missionlang.signals import STANDARD_SIGNALS
from missionlang.units import Dim, UnitError, convert, parse_quantity, parse_unit

SCENARIO_SCHEMA_FILE = "scenario.schema.json"
DEFAULT_UNTIL_S = 60.0
_SECOND = Dim(s=1)
#: The plugin faults the interpreter reports (Fault.where), for 'fault:' expectations.
FAULT_WHERE = ("load", "prepare", "start", "step", "stop", "result", "commands", "signals",
               "guard", "action", "chain", "command")
# Each expectation's kind key, and the other keys that go with it.
_EXPECT_KEYS: dict[str, frozenset[str]] = {
    "state": frozenset({"entered", "never", "count", "within"}),
    "sequence": frozenset({"within"}),
    "active": frozenset({"at"}),
    "running": frozenset({"at"}),
    "final": frozenset(),
    "final_state": frozenset(),
    "task": frozenset(),
    "signal": frozenset({"min", "max", "within"}),
    "unhandled": frozenset({"never", "count", "within"}),
    "fault": frozenset({"in", "matching", "never", "count", "within"}),
    "command": frozenset({"value", "never", "count", "within"}),
}


def scenario_schema() -> dict[str, Any]:
    return load_schema(SCENARIO_SCHEMA_FILE)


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
    problem = path_problem(mission_path)
    if problem is not None:
        said = "does not exist" if problem.startswith("no such file") else f"cannot be read " \
            f"({problem[:200]})"
        return None, [source.diagnostic(("mission",), "ML307", f"mission "
                                        f"'{str(data['mission'])[:200]}' {said}",
                                        hint="the path is relative to the scenario file")]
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
    start_in = checker.state(data["start_in"], ("start_in",)) if "start_in" in data else None
    variables = checker.variables(data.get("vars") or {})
    until = checker.duration(data.get("until", DEFAULT_UNTIL_S), ("until",))
    world = None
    if "world" in data:
        world = (p.parent / data["world"]).resolve()
        if path_problem(world) is not None:
            checker.problems.append(source.diagnostic(("world",), "ML307", f"world file "
                                                      f"'{data['world']}' does not exist"))
    if checker.problems:
        return None, checker.problems
    # Absolute steps in time order; relative ones keep their file order after them.
    ordered = sorted(timeline, key=lambda s: (not s.at.absolute, s.at.plus_s
                                              if s.at.absolute else 0.0))
    return Scenario(
        name=data["name"], file=source.file, mission=mission, adapter=data.get("adapter"),
        world=world, seed=int(data.get("seed", 0)), until_s=until or DEFAULT_UNTIL_S,
        signals=dict(data.get("signals") or {}), timeline=tuple(ordered), expect=expect,
        start_in=start_in, variables=variables,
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

    def problem(self, path: tuple[Any, ...], code: str, message: str, *,
                hint: str | None = None, key: bool = False) -> None:
        self.problems.append(self.source.diagnostic(path, code, message, hint=hint, key=key))

    def duration(self, raw: Any, path: tuple[Any, ...]) -> float:
        try:
            q = parse_quantity(raw)
        except UnitError as exc:
            self.problem(path, "ML306", exc.message, hint=exc.hint)
            return 0.0
        if q.dim != _SECOND and not (isinstance(raw, (int, float))):
            self.problem(path, "ML306", f"expected a duration, got '{raw}'")
            return 0.0
        return q.value

    def time(self, raw: Any, path: tuple[Any, ...]) -> TimeRef:
        """A duration from the start, or {entered|exited: STATE, plus: D, entry: N}."""
        if not isinstance(raw, Mapping):
            return TimeRef(self.duration(raw, path))
        edge = "entered" if "entered" in raw else "exited"
        state = self.state(raw[edge], (*path, edge))
        plus = self.duration(raw["plus"], (*path, "plus")) if "plus" in raw else 0.0
        return TimeRef(plus, state, edge, int(raw.get("entry", 1)))

    def state(self, name: str, path: tuple[Any, ...]) -> str:
        states = self.mission.states
        if name in states:
            return name
        matches = [q for q in states if q.endswith("." + name)]
        if len(matches) == 1:
            return matches[0]
        if matches:
            self.problem(path, "ML312", f"'{name}' is ambiguous: it names "
                         + ", ".join(f"'{m}'" for m in matches),
                         hint="write the full dotted path")
        else:
            shorts = {q.rsplit(".", 1)[-1] for q in states} | set(states)
            self.problem(path, "ML300", f"mission '{self.mission.name}' has no state "
                         f"'{name}'", hint=suggestion_hint(name, shorts, "states"))
        return name

    def event(self, name: str, path: tuple[Any, ...]) -> None:
        if name not in self.mission.events:
            declared = [e for e in self.mission.events if e != ir.ABORT_EVENT]
            self.problem(path, "ML304", f"mission '{self.mission.name}' declares no event "
                         f"'{name}'", hint=suggestion_hint(name, declared, "events"))

    def signal(self, name: str, path: tuple[Any, ...], key: bool = False,
               readable: bool = False) -> None:
        """A signal the scenario sets (an adapter's), or with ``readable`` one it bounds: also
        a mission variable (var.NAME) or a signal a behavior of the mission publishes."""
        known = set(STANDARD_SIGNALS)
        if readable:
            known |= self.readable()
        if name not in known:
            self.problem(path, "ML401", f"unknown signal '{name}'", key=key,
                         hint=suggestion_hint(name, known, "signals"))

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

    def variables(self, raw: Mapping[str, Any]) -> dict[str, float | bool]:
        """``vars:``: each a declared variable, its value of the variable's type and unit."""
        out: dict[str, float | bool] = {}
        declared = self.mission.variables
        for name, value in raw.items():
            path = ("vars", name)
            var = declared.get(name)
            if var is None:
                self.problem(path, "ML317", f"mission '{self.mission.name}' has no variable "
                             f"'{name}'", key=True,
                             hint=suggestion_hint(name, declared, "variables") if declared
                             else "the mission declares no variables")
                continue
            if isinstance(var.value, bool):
                if not isinstance(value, bool):
                    self.problem(path, "ML317", f"variable '{name}' is true or false, got "
                                 f"{value!r}")
                else:
                    out[name] = value
                continue
            if isinstance(value, bool):
                self.problem(path, "ML317", f"variable '{name}' is a number, got {value!r}")
                continue
            try:
                dim = parse_unit(var.unit)[1] if var.unit else Dim()
                out[name] = convert(value, dim)
            except UnitError as exc:
                self.problem(path, "ML306", f"variable '{name}': {exc.message}", hint=exc.hint)
        return out

    def step(self, i: int, data: Mapping[str, Any]) -> Step:
        path: tuple[Any, ...] = ("timeline", i)
        at = self.time(data["at"], (*path, "at"))
        until: TimeRef | None = None
        if "until" in data:
            until = self.time(data["until"], (*path, "until"))
        elif "for" in data:
            span = self.duration(data["for"], (*path, "for"))
            until = TimeRef(at.plus_s + span, at.state, at.edge, at.entry)
        event = data.get("event")
        if event is not None:
            self.event(event, (*path, "event"))
        values = data.get("set")
        for name in values or {}:
            self.signal(name, (*path, "set", name), key=True)
        fault = None
        if "fault" in data:
            if until is not None and not until.absolute and \
                    (until.state, until.edge, until.entry) != (at.state, at.edge, at.entry):
                self.problem((*path, "until"), "ML204", "a fault's 'until' is a time, or "
                             "relative to the same entry as its 'at'",
                             hint="give how long it lasts with 'for: 2 s'")
            fault = self.fault(data, path, at.plus_s, until.plus_s if until else None)
        outcome, state = data.get("outcome"), None
        if outcome is not None:
            state = self.outcome_state(data, path, at, outcome)
        return Step(at, event, values, until, self.source.mark(path).line, fault, outcome,
                    state)

    def outcome_state(self, data: Mapping[str, Any], path: tuple[Any, ...], at: TimeRef,
                      outcome: str) -> str | None:
        if "in" in data:
            state = self.state(data["in"], (*path, "in"))
        elif at.state is not None:
            state = at.state
        else:
            self.problem((*path, "outcome"), "ML204", "an injected outcome needs the state "
                         "whose behavior ends", hint="add 'in: STATE', or give 'at' relative "
                         "to the state: 'at: {entered: pick, plus: 1 s}'")
            return None
        st = self.mission.states.get(state)
        if st is None:
            return None
        if st.behavior is None:
            self.problem((*path, "outcome"), "ML303", f"state '{state}' runs no behavior, so "
                         f"it has no outcome '{outcome}'")
        elif outcome not in st.outcomes and outcome != "error":
            self.problem((*path, "outcome"), "ML303", f"behavior '{st.behavior}' of state "
                         f"'{state}' has no outcome '{outcome}'",
                         hint=suggestion_hint(outcome, (*st.outcomes, "error"), "outcomes"))
        return state

    def fault(self, data: Mapping[str, Any], path: tuple[Any, ...], at: float,
              until: float | None) -> Fault | None:
        """The step's fault with its arguments in SI, or None (and ML316) when it is bad."""
        kind_name = data["fault"]
        kind = FAULT_KINDS.get(kind_name)
        if kind is None:
            self.problem((*path, "fault"), "ML316", f"unknown fault '{kind_name}'",
                         hint=suggestion_hint(kind_name, FAULT_KINDS, "faults"))
            return None
        args: dict[str, Any] = {}
        ok = True
        for name, raw in (data.get("with") or {}).items():
            spec = kind.args.get(name)
            if spec is None:
                self.problem((*path, "with", name), "ML316", f"fault '{kind_name}' has no "
                             f"argument '{name}'", key=True,
                             hint=suggestion_hint(name, kind.args, "arguments") if kind.args
                             else f"'{kind_name}' takes no arguments")
                ok = False
                continue
            if spec.dim is None:
                if isinstance(raw, bool) or not isinstance(raw, int):
                    self.problem((*path, "with", name), "ML316", f"fault '{kind_name}': "
                                 f"'{name}' must be a whole number, got {raw!r}")
                    ok = False
                else:
                    args[name] = raw
                continue
            try:
                q = parse_quantity(raw)
            except UnitError as exc:
                self.problem((*path, "with", name), "ML306", exc.message, hint=exc.hint)
                ok = False
                continue
            if q.dim != spec.dim and not isinstance(raw, (int, float)):
                self.problem((*path, "with", name), "ML316", f"fault '{kind_name}': '{name}' "
                             f"is in {spec.unit}, got '{raw}'",
                             hint=f"e.g. '{name}: 2 {spec.unit}'")
                ok = False
                continue
            args[name] = q.value
        if not ok:
            return None
        fault = Fault(kind_name, at, until, args)
        for problem in fault_problems(fault):
            self.problem((*path, "fault"), "ML316", problem)
            ok = False
        return fault if ok else None

    def expectation(self, i: int, data: Mapping[str, Any]) -> Expectation:
        path: tuple[Any, ...] = ("expect", i)
        line = self.source.mark(path).line
        kind = next(k for k in _EXPECT_KEYS if k in data)
        allowed = _EXPECT_KEYS[kind] | {kind, "description"}
        for key in data:
            if key not in allowed:
                self.problem((*path, key), "ML204", f"'{key}' does not go with '{kind}'",
                             key=True, hint=f"'{kind}' takes "
                             + (", ".join(sorted(_EXPECT_KEYS[kind])) or "nothing else"))
        if data.get("never") and "count" in data:
            self.problem((*path, "count"), "ML204", "'count' and 'never' together",
                         key=True, hint="'never: true' is 'count: 0'")
        window = None
        if "within" in data:
            lo, hi = (self.time(v, (*path, "within", j)) for j, v in enumerate(data["within"]))
            window = (lo, hi)
        common: dict[str, Any] = {"line": line, "window": window,
                                  "description": data.get("description", ""),
                                  "count": data.get("count"),
                                  "never": bool(data.get("never"))}
        if kind == "state":
            state = self.state(data["state"], (*path, "state"))
            never = bool(data.get("never")) or data.get("entered") is False
            return Expectation("never" if never else "entered", state=state,
                               **{**common, "never": never})
        if kind == "sequence":
            states = tuple(self.state(n, (*path, "sequence", j))
                           for j, n in enumerate(data["sequence"]))
            return Expectation("sequence", states=states, **common)
        if kind in ("active", "running"):
            if "at" not in data:
                self.problem(path, "ML204", f"'{kind}' needs 'at' (the time)",
                             hint=f"e.g. '- {{{kind}: ..., at: 12 s}}'")
                return Expectation(kind, **common)
            at = self.time(data["at"], (*path, "at"))
            if kind == "active":
                state = self.state(data["active"], (*path, "active"))
                return Expectation("active", state=state, at=at, **common)
            return Expectation("running", at=at, running=bool(data["running"]), **common)
        if kind == "final":
            return Expectation("final", final=data["final"], **common)
        if kind == "final_state":
            state = self.state(data["final_state"], (*path, "final_state"))
            return Expectation("final_state", state=state, **common)
        if kind == "task":
            return Expectation("task", task=data["task"], **common)
        if kind == "unhandled":
            event = data["unhandled"]
            if event is False:
                self.problem((*path, "unhandled"), "ML204", "'unhandled: false' checks "
                             "nothing", hint="write 'unhandled: true, never: true' for "
                             "'no event is dropped'")
            elif isinstance(event, str):
                self.event(event, (*path, "unhandled"))
            return Expectation("unhandled", event=event if isinstance(event, str) else None,
                               **common)
        if kind == "fault":
            where = data["fault"]
            if where is False or (isinstance(where, str) and where not in FAULT_WHERE):
                self.problem((*path, "fault"), "ML204", f"no plugin fault '{where}'",
                             hint=f"one of {', '.join(FAULT_WHERE)}, or true for any")
            in_state = self.state(data["in"], (*path, "in")) if "in" in data else None
            return Expectation("fault", where=where if isinstance(where, str) else None,
                               state=in_state, matching=data.get("matching"), **common)
        if kind == "command":
            return Expectation("command", command=data["command"], value=data.get("value"),
                               has_value="value" in data, **common)
        self.signal(data["signal"], (*path, "signal"), readable=True)
        if "min" not in data and "max" not in data:
            self.problem(path, "ML204", "a signal expectation needs 'min' or 'max'",
                         hint="e.g. '- {signal: battery.percent, min: 20}'")
        return Expectation("signal", signal=data["signal"], minimum=data.get("min"),
                           maximum=data.get("max"), **common)
