"""Compiler: mission files → Mission IR, collecting every problem of every file on the way.

Owns the rules the schema cannot express: param substitution and CLI overrides, quantities to SI,
sub-missions bound with ``use:`` (relative to the including file, inside the mission's root
folder, no cycles), name resolution of state references, behavior lookup through the registry
and validation of ``with:`` against each behavior's params schema (defaults applied), outcome,
event, action and signal checks, and guard compilation. Imports the loader, schema, registry,
units, signals and guards; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from missionlang import ir
from missionlang.actions import ActionSpec, actions
from missionlang.behavior import UNIT_KEYWORD, Behavior, outcomes_of
from missionlang.diagnostics import Diagnostic, JsonPath, Severity, suggestion_hint
from missionlang.guards import CheckedValue, GuardError, check_guard, check_value, parse_guard
from missionlang.loader import SourceMap, load_file, load_text, path_problem
from missionlang.registry import PluginLoadError, Registry, UnknownPlugin, behaviors
from missionlang.schema import ValueChecker, validate_data
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue, SignalSpec, SignalType
from missionlang.units import DIMENSIONLESS, Dim, Quantity, UnitError, describe, parse_quantity
from missionlang.units import parse_unit as _parse_unit

# The compiler's vocabulary; tests tie these to the schema so the two cannot drift apart.
#: The highest tick rate a mission may ask for (the sim's physics steps at 1 kHz).
MAX_RATE_HZ = 1000.0
MISSION_KEYS = frozenset({"missionlang", "name", "description", "rate", "adapter", "world",
                          "params", "events", "variables", "initial", "safe_state", "interrupts",
                          "states"})
STATE_KEYS = frozenset({"description", "behavior", "with", "use", "enter", "exit",
                        "transitions", "final", "states", "initial", "history"})
TRANSITION_KEYS = frozenset({"event", "outcome", "when", "after", "to", "do", "recovery",
                             "retry", "description"})
INTERRUPT_KEYS = frozenset({"when", "event", "to", "except", "do", "description", "resume"})
RETRY_KEYS = frozenset({"max", "then"})
PARAM_LONG_KEYS = frozenset({"default", "unit", "min", "max", "description"})
FINAL_KINDS = frozenset(k.value for k in ir.FinalKind)
HISTORY_SUFFIX = "history"  # 'to: STATE.history' (S27)
_REQUIRED_KEYS = ("missionlang", "name", "initial", "states")


def _is_expression(text: str) -> bool:
    """Whether a ``set`` value is an expression rather than a quantity: it names a signal or
    variable, a param, or uses an operator (``var.count + 1``, ``pose.z``, ``not var.on``)."""
    try:
        parse_quantity(text)
    except UnitError:
        return True
    return False


_GUARD_PARAM = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")
ROOT_ONLY_KEYS = ("interrupts", "safe_state", "rate", "adapter", "world")

DEFAULT_RATE_HZ = 50.0
_REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")
_SECOND = Dim(s=1)
_HERTZ = Dim(s=-1)


@dataclass(frozen=True)
class ParamValue:
    """A param as the compiler sees it: SI value, and its dimension when it is a quantity."""

    name: str
    value: Any
    dim: Dim | None  # None: not a quantity (text, boolean, list, mapping)
    flexible: bool  # a bare number: fits any dimension, taken as SI
    description: str = ""
    overridden: bool = False
    origin: ir.Origin = ir.Origin("", 0, 0)
    minimum: float | None = None  # declared bounds (long form), SI
    maximum: float | None = None
    scale: float = 1.0  # long form with 'unit': a bare number is in that unit (5 with cm: 0.05)

    def for_guard(self) -> Any:
        if isinstance(self.value, bool):
            return self.value
        if self.dim is not None and not self.flexible:
            return Quantity(float(self.value), self.dim)
        if isinstance(self.value, (int, float)):
            return float(self.value)
        return self.value


@dataclass
class CompileResult:
    mission: ir.Mission | None
    diagnostics: list[Diagnostic]

    @property
    def ok(self) -> bool:
        return self.mission is not None and not any(
            d.severity is Severity.ERROR for d in self.diagnostics)


@dataclass
class _Unit:
    """One mission file being compiled: its data, source map, param scope and name prefix."""

    path: Path
    display: str
    source: SourceMap
    data: dict[str, Any]
    # JSON paths with schema problems; the elements holding them are skipped, not compiled.
    broken: frozenset[JsonPath] = frozenset()
    params: dict[str, ParamValue] = field(default_factory=dict)
    # Params whose declaration has a problem already reported: references stay quiet.
    failed_params: set[str] = field(default_factory=set)

    def is_broken(self, path: JsonPath) -> bool:
        """True when a schema problem lies at ``path`` or anywhere inside it."""
        n = len(path)
        return any(b[:n] == path for b in self.broken)


@dataclass
class _Node:
    qname: str
    short: str
    parent: str | None
    data: dict[str, Any]
    unit: _Unit
    path: JsonPath
    children: list[str] = field(default_factory=list)
    initial: str | None = None
    used_file: str | None = None
    # Its children could not be built (a broken 'use' or 'states'): its outcomes are unknown.
    incomplete: bool = False

    def suspect(self) -> bool:
        """True when the state itself has a problem already reported, so checks that depend on
        its shape (which outcomes it has) would only repeat that problem."""
        n = len(self.path)
        return self.incomplete or any(b[:n] == self.path and len(b) <= n + 1
                                      for b in self.unit.broken)


class _Problems:
    def __init__(self) -> None:
        self.items: list[Diagnostic] = []

    def add(self, unit: _Unit | SourceMap, path: JsonPath, code: str, message: str,
            hint: str | None = None, *, key: bool = False, column_offset: int = 0) -> None:
        source = unit.source if isinstance(unit, _Unit) else unit
        self.items.append(source.diagnostic(path, code, message, hint=hint, key=key,
                                            column_offset=column_offset))


def display_path(path: Path) -> str:
    """A stable, readable name for a file: relative to the working directory when inside it."""
    try:
        rel = os.path.relpath(path, Path.cwd())
    except ValueError:
        return str(path)
    return str(path) if rel.startswith("..") else rel


def compile_file(
    path: str | Path,
    *,
    overrides: Mapping[str, str] | None = None,
    registry: Registry[type[Behavior]] | None = None,
    signals: SignalCatalogue | None = None,
    display: str | None = None,
) -> CompileResult:
    """Load, validate and compile a mission file and every sub-mission it uses."""
    p = Path(path)
    loaded = load_file(p, display or str(path))
    if not loaded.ok:
        return CompileResult(None, loaded.diagnostics)
    return _compile_loaded(p, loaded.data, loaded.source, overrides, registry, signals)


def compile_text(
    text: str,
    *,
    name: str = "<string>",
    base_dir: str | Path = ".",
    overrides: Mapping[str, str] | None = None,
    registry: Registry[type[Behavior]] | None = None,
    signals: SignalCatalogue | None = None,
) -> CompileResult:
    """Compile mission text; ``use:`` paths resolve relative to ``base_dir``."""
    loaded = load_text(text, name)
    if not loaded.ok:
        return CompileResult(None, loaded.diagnostics)
    fake = Path(base_dir) / (Path(name).name if name != "<string>" else "mission.yaml")
    return _compile_loaded(fake, loaded.data, loaded.source, overrides, registry, signals)


def _compile_loaded(path: Path, data: Any, source: SourceMap,
                    overrides: Mapping[str, str] | None,
                    registry: Registry[type[Behavior]] | None,
                    signals: SignalCatalogue | None) -> CompileResult:
    problems = validate_data(data, source)
    skeleton = isinstance(data, dict) and all(k in data for k in _REQUIRED_KEYS)
    if not skeleton or any(_fatal(d.path) for d in problems):
        return CompileResult(None, problems)
    unit = _Unit(path.resolve(), source.file, source, data,
                 broken=frozenset(d.path for d in problems))
    compiler = _Compiler(unit, registry or behaviors(), signals or STANDARD_SIGNALS)
    mission = compiler.run(overrides or {})
    diags = _ordered(problems + compiler.problems.items, compiler.files)
    if any(d.severity is Severity.ERROR for d in diags):
        return CompileResult(None, diags)
    return CompileResult(mission, diags)


def _fatal(path: JsonPath) -> bool:
    """A schema problem the compiler cannot work around: the file's skeleton is broken.

    Problems inside one state, transition, interrupt, param or event only make the compiler skip
    that element, so it can still report every other problem of the file.
    """
    if not path:
        return True
    if path[0] in ("states", "interrupts", "params", "events"):
        return len(path) < 2
    return path[0] in MISSION_KEYS


def _ordered(diags: list[Diagnostic], files: Sequence[str]) -> list[Diagnostic]:
    rank = {f: i for i, f in enumerate(files)}
    return sorted(diags, key=lambda d: (rank.get(d.file, -1) if d.line else -2, d.line,
                                        d.column))


class _Compiler:
    def __init__(self, root: _Unit, registry: Registry[type[Behavior]],
                 signals: SignalCatalogue):
        self.root = root
        self.root_dir = root.path.parent
        self.registry = registry
        self.base_signals = signals
        self.problems = _Problems()
        self.nodes: dict[str, _Node] = {}
        self.events: dict[str, str] = {ir.ABORT_EVENT: "built in: go to safe_state"}
        self.files: list[str] = [root.display]
        self.behavior_classes: dict[str, type[Behavior]] = {}
        self.signals_used: set[str] = set()
        self.variables: dict[str, ir.Variable] = {}
        self.params_declared: dict[tuple[str, str], ir.Origin] = {}
        self.params_used: set[tuple[str, str]] = set()
        self.event_origins: dict[str, ir.Origin] = {}
        self.pending_ignores: list[tuple[_Unit, str, str | None, list[str]]] = []
        self.pending_only: list[tuple[_Unit, str, str | None, list[str]]] = []
        self.variable_dims: dict[str, Dim | None] = {}  # None: a bool

    # ------------------------------------------------------------------ driver
    def run(self, overrides: Mapping[str, str]) -> ir.Mission | None:
        root = self.root
        data = root.data
        root.params = self.params(root, data.get("params") or {}, ("params",))
        self.apply_overrides(root, overrides)
        self.collect_events(root)
        self.collect_variables(root)
        self.build_states(root, data["states"], ("states",), parent=None, stack=(root.path,))
        # Behaviors publish signals of their own: guards may read them; so are the variables.
        catalogue = self.base_signals
        if self.variables:
            catalogue = catalogue.merge(SignalCatalogue(
                SignalSpec(f"var.{v.name}", SignalType.BOOL if isinstance(v.value, bool)
                           else SignalType.FLOAT, v.unit, "mission variable", "mission")
                for v in self.variables.values()))
        for name in sorted({n.data["behavior"] for n in self.nodes.values()
                            if isinstance(n.data.get("behavior"), str)}):
            cls = self.behavior_class(name, None)
            if cls is not None and cls.publishes:
                try:
                    catalogue = catalogue.merge(SignalCatalogue(cls.publishes))
                except ValueError as exc:
                    self.problems.add(root, (), "ML301", str(exc))
        self.catalogue = catalogue

        initial = self.resolve_ref(root, data["initial"], None, ("initial",))
        safe_state = None
        if "safe_state" in data:
            safe_state = self.resolve_ref(root, data["safe_state"], None, ("safe_state",))
        interrupts = tuple(
            self.interrupt(root, i, item) for i, item in enumerate(data.get("interrupts") or ())
            if isinstance(item, dict) and ("interrupts", i) not in root.broken
        )
        states = {q: self.state(node) for q, node in list(self.nodes.items())}
        ignores = self.event_ignores()
        rate = self.quantity(root, data.get("rate", DEFAULT_RATE_HZ), _HERTZ, ("rate",))
        if rate is not None and rate <= 0:
            self.problems.add(root, ("rate",), "ML306", "the tick rate must be positive")
        elif rate is not None and rate > MAX_RATE_HZ:
            # each tick is a full interpreter step: a rate past the simulation's own physics
            # rate never finishes a second of mission time
            self.problems.add(root, ("rate",), "ML306", f"the tick rate must be at most "
                              f"{MAX_RATE_HZ:g} Hz, got {rate:g} Hz",
                              hint="missions tick at 10-100 Hz (the paper's system: 50 Hz)")
            rate = None
        world = None
        if "world" in data:
            world_path = self.contained_path(root, data["world"], ("world",), what="world file")
            world = str(world_path) if world_path else None
        if any(d.severity is Severity.ERROR for d in self.problems.items):
            return None
        assert initial is not None
        return ir.Mission(
            name=data["name"],
            file=root.display,
            description=data.get("description", ""),
            rate_hz=float(rate or DEFAULT_RATE_HZ),
            adapter=data.get("adapter"),
            world=world,
            params=ir.frozen_map({k: self.ir_param(v) for k, v in root.params.items()}),
            events=ir.frozen_map(self.events),
            initial=initial,
            safe_state=safe_state,
            interrupts=tuple(i for i in interrupts if i is not None),
            states=ir.frozen_map({k: v for k, v in states.items() if v is not None}),
            top_level=tuple(n.qname for n in self.nodes.values() if n.parent is None),
            signals_used=frozenset(self.signals_used),
            files=tuple(self.files),
            variables=ir.frozen_map(self.variables),
            params_declared=tuple((f, n, o) for (f, n), o in self.params_declared.items()),
            params_used=frozenset(self.params_used),
            event_origins=ir.frozen_map(self.event_origins),
            event_ignores=ir.frozen_map(ignores),
        )

    # ------------------------------------------------------------------ params
    def params(self, unit: _Unit, spec: Mapping[str, Any], path: JsonPath,
               bindings: Mapping[str, tuple[Any, _Unit, JsonPath]] | None = None
               ) -> dict[str, ParamValue]:
        """The param scope of a file: declared defaults, then ``with:`` bindings of a 'use'."""
        out: dict[str, ParamValue] = {}
        for name, decl in spec.items():
            p = (*path, name)
            if unit.is_broken(p):
                unit.failed_params.add(name)
                continue
            origin = self.origin(unit, p)
            self.params_declared.setdefault((unit.display, name), origin)
            long_form = isinstance(decl, dict) and "default" in decl and set(decl) <= \
                PARAM_LONG_KEYS
            if long_form:
                value = self.param_long(unit, name, decl, p, origin)
            else:
                value = self.param_value(unit, name, decl, p, origin)
            if value is not None:
                out[name] = value
            else:
                unit.failed_params.add(name)
        for name, (raw, at_unit, at_path) in (bindings or {}).items():
            if name not in out:
                self.problems.add(at_unit, at_path, "ML305",
                                  f"the sub-mission has no param '{name}'",
                                  hint=suggestion_hint(name, out, "params"), key=True)
                continue
            declared = out[name]
            before = len(self.problems.items)
            if isinstance(raw, str) and (m := _REF.match(raw)):
                # A param of the including file: its dimension must fit, like a literal's.
                source = self.lookup_param(at_unit, m.group(1), at_path)
                bound = None if source is None else self.bind_param(at_unit, declared, source,
                                                                    at_path)
            else:
                raw = self.substitute(at_unit, raw, at_path)
                bound = None if raw is _Missing else self.coerce_to(at_unit, declared, raw,
                                                                    at_path)
            for i in range(before, len(self.problems.items)):
                d = self.problems.items[i]
                if not d.message.startswith(f"param '{name}'"):
                    d = dataclasses.replace(d, message=f"param '{name}' of sub-mission "
                                            f"{unit.display}: {d.message}")
                self.problems.items[i] = d
            if bound is not None:
                out[name] = bound
        return out

    def bind_param(self, unit: _Unit, declared: ParamValue, source: ParamValue,
                   path: JsonPath) -> ParamValue | None:
        """Bind a sub-mission param to a param of the including file."""
        fits = (
            declared.dim is None and source.dim is None
            and (declared.value is None or type(source.value) is type(declared.value))
            or declared.dim is not None and source.dim is not None
            and (declared.flexible or source.flexible or declared.dim == source.dim)
        )
        if not fits:
            self.problems.add(unit, path, "ML306", f"param '{declared.name}' is "
                              f"{_what(declared)}, but '${source.name}' is {_what(source)}")
            return None
        value = dataclasses.replace(
            source, name=declared.name, description=declared.description,
            minimum=declared.minimum, maximum=declared.maximum, scale=declared.scale,
            dim=source.dim if declared.flexible or source.dim is None else declared.dim,
            flexible=declared.flexible and source.flexible)
        return value if self.check_bounds(unit, value, path) else None

    def param_value(self, unit: _Unit, name: str, raw: Any, path: JsonPath,
                    origin: ir.Origin, description: str = "") -> ParamValue | None:
        if isinstance(raw, bool) or raw is None:
            return ParamValue(name, raw, None, False, description, origin=origin)
        if isinstance(raw, (int, float)):
            return ParamValue(name, raw, DIMENSIONLESS, True, description, origin=origin)
        if isinstance(raw, str):
            if _REF.match(raw):
                self.problems.add(unit, path, "ML305", "a param cannot refer to another param",
                                  hint="write the value itself")
                return None
            if raw[:1].isdigit() or raw[:1] in "+-.":
                try:
                    q = parse_quantity(raw)
                except UnitError as exc:
                    self.problems.add(unit, path, "ML306", str(exc.message), hint=exc.hint)
                    return None
                return ParamValue(name, q.value, q.dim, False, description, origin=origin)
            return ParamValue(name, raw, None, False, description, origin=origin)
        return ParamValue(name, raw, None, False, description, origin=origin)

    def param_long(self, unit: _Unit, name: str, decl: Mapping[str, Any], path: JsonPath,
                   origin: ir.Origin) -> ParamValue | None:
        description = decl.get("description", "")
        value = self.param_value(unit, name, decl["default"], (*path, "default"), origin,
                                 description)
        if value is None:
            return None
        if "unit" in decl:
            try:
                scale, dim = _parse_unit(decl["unit"])
            except UnitError as exc:
                self.problems.add(unit, (*path, "unit"), "ML306", exc.message, hint=exc.hint)
                return None
            if value.dim is None or (not value.flexible and value.dim != dim):
                self.problems.add(unit, (*path, "default"), "ML306",
                                  f"param '{name}' is declared in {decl['unit']} but its "
                                  f"default is {_what(value)}")
                return None
            si = float(value.value) * scale if value.flexible else float(value.value)
            value = ParamValue(name, si, dim, False, description, origin=origin, scale=scale)
        bounds: dict[str, float | None] = {}
        for key in ("min", "max"):
            if key not in decl:
                continue
            bound = decl[key]
            if isinstance(bound, str) and _REF.match(bound):
                self.problems.add(unit, (*path, key), "ML305", "a param cannot refer to another "
                                  "param", hint="write the value itself")
                continue
            expected = value.dim if value.dim is not None else DIMENSIONLESS
            if isinstance(bound, (int, float)) and not isinstance(bound, bool):
                bound = float(bound) * value.scale
            bounds[key] = self.quantity(unit, bound, expected, (*path, key))
        value = dataclasses.replace(value, minimum=bounds.get("min"), maximum=bounds.get("max"))
        self.check_bounds(unit, value, (*path, "default"))
        return value

    def check_bounds(self, unit: _Unit, value: ParamValue, path: JsonPath) -> bool:
        if not isinstance(value.value, (int, float)) or isinstance(value.value, bool):
            return True
        lo, hi = value.minimum, value.maximum
        shown = _show(value.value, value.dim)
        if lo is not None and value.value < lo:
            self.problems.add(unit, path, "ML305", f"param '{value.name}' = {shown} is below "
                              f"its minimum {_show(lo, value.dim)}")
            return False
        if hi is not None and value.value > hi:
            self.problems.add(unit, path, "ML305", f"param '{value.name}' = {shown} is above "
                              f"its maximum {_show(hi, value.dim)}")
            return False
        return True

    def coerce_to(self, unit: _Unit, declared: ParamValue, raw: Any, path: JsonPath,
                  overridden: bool = False) -> ParamValue | None:
        """A new value for a declared param, converted to its dimension and range-checked."""
        origin = self.origin(unit, path) if unit is not None else declared.origin
        if declared.dim is not None and not isinstance(raw, bool):
            expected = declared.dim
            if declared.flexible:
                # A bare-number default fits any quantity; keep the new value's own dimension.
                if isinstance(raw, (int, float)):
                    value = ParamValue(declared.name, raw, DIMENSIONLESS, True,
                                       declared.description, overridden, origin)
                elif isinstance(raw, str):
                    try:
                        q = parse_quantity(raw)
                    except UnitError as exc:
                        self.problems.add(unit, path, "ML306", exc.message, hint=exc.hint)
                        return None
                    value = ParamValue(declared.name, q.value, q.dim, False,
                                       declared.description, overridden, origin)
                else:
                    self.problems.add(unit, path, "ML305", f"param '{declared.name}' needs a "
                                      f"number, got {_type_words(raw)}")
                    return None
            else:
                if isinstance(raw, (int, float)):
                    raw = float(raw) * declared.scale
                si = self.quantity(unit, raw, expected, path)
                if si is None:
                    return None
                value = ParamValue(declared.name, si, expected, False, declared.description,
                                   overridden, origin, scale=declared.scale)
            value = dataclasses.replace(value, minimum=declared.minimum, maximum=declared.maximum)
            if not self.check_bounds(unit, value, path):
                return None
            return value
        if isinstance(declared.value, bool) and not isinstance(raw, bool):
            self.problems.add(unit, path, "ML305", f"param '{declared.name}' is true or false, "
                              f"got {_type_words(raw)}")
            return None
        if declared.value is not None and not isinstance(declared.value, bool) and \
                type(raw) is not type(declared.value):
            self.problems.add(unit, path, "ML305", f"param '{declared.name}' is "
                              f"{_type_words(declared.value)}, got {_type_words(raw)}")
            return None
        return ParamValue(declared.name, raw, None, False, declared.description, overridden,
                          origin)

    def apply_overrides(self, unit: _Unit, overrides: Mapping[str, str]) -> None:
        cli = SourceMap("--set", [])
        for name, text in overrides.items():
            if name not in unit.params:
                self.problems.items.append(Diagnostic(
                    "--set", 0, 0, "ML305", f"--set {name}={text}: the mission has no param "
                    f"'{name}'", hint=suggestion_hint(name, unit.params, "params")))
                continue
            if not text.strip():
                self.problems.items.append(Diagnostic(
                    "--set", 0, 0, "ML305", f"--set {name}=: no value given",
                    hint=f"write --set {name}=VALUE"))
                continue
            parsed = load_text(text, "--set")
            if not parsed.ok:
                self.problems.items.append(Diagnostic(
                    "--set", 0, 0, "ML305", f"--set {name}={text}: "
                    f"{parsed.diagnostics[0].message}", hint=parsed.diagnostics[0].hint))
                continue
            before = len(self.problems.items)
            value = self.coerce_to(_Unit(unit.path, "--set", cli, {}), unit.params[name],
                                   parsed.data, (name,), overridden=True)
            for i in range(before, len(self.problems.items)):
                d = self.problems.items[i]
                self.problems.items[i] = Diagnostic("--set", 0, 0, d.code,
                                                    f"--set {name}={text}: {d.message}",
                                                    hint=d.hint)
            if value is not None:
                unit.params[name] = value

    def ir_param(self, p: ParamValue) -> ir.Param:
        unit = "" if p.dim is None or p.flexible else str(p.dim)
        return ir.Param(p.name, p.value, unit, p.description, p.overridden, p.origin)

    # ------------------------------------------------------------------ values
    def origin(self, unit: _Unit, path: JsonPath) -> ir.Origin:
        m = unit.source.mark(path)
        return ir.Origin(unit.display, m.line, m.column)

    def substitute(self, unit: _Unit, value: Any, path: JsonPath) -> Any:
        """Replace every ``$name`` (a whole string) by the param's SI value."""
        if isinstance(value, str):
            m = _REF.match(value)
            if not m:
                return value
            param = self.lookup_param(unit, m.group(1), path)
            return _Missing if param is None else param.value
        if isinstance(value, list):
            return [self.substitute(unit, v, (*path, i)) for i, v in enumerate(value)]
        if isinstance(value, dict):
            return {k: self.substitute(unit, v, (*path, k)) for k, v in value.items()}
        return value

    def lookup_param(self, unit: _Unit, name: str, path: JsonPath) -> ParamValue | None:
        self.params_used.add((unit.display, name))
        if name in unit.params:
            return unit.params[name]
        if name in unit.failed_params:
            return None
        self.problems.add(unit, path, "ML305", f"'${name}' refers to no param",
                          hint=suggestion_hint(name, unit.params, "params") +
                          " Declare it under 'params:'.")
        return None

    def quantity(self, unit: _Unit, raw: Any, expected: Dim, path: JsonPath) -> float | None:
        """``raw`` (number, unit string or $param) in SI units of ``expected``, or None."""
        if isinstance(raw, str) and (m := _REF.match(raw)):
            param = self.lookup_param(unit, m.group(1), path)
            if param is None:
                return None
            if param.dim is None or isinstance(param.value, bool):
                self.problems.add(unit, path, "ML306", f"'${param.name}' is "
                                  f"{_type_words(param.value)}; expected "
                                  f"{describe(expected, article=True, unit=True)}")
                return None
            if not param.flexible and param.dim != expected:
                self.problems.add(unit, path, "ML306", f"'${param.name}' is "
                                  f"{describe(param.dim, article=True, unit=True)}; expected "
                                  f"{describe(expected, article=True, unit=True)}")
                return None
            return float(param.value)
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            self.problems.add(unit, path, "ML306", f"expected "
                              f"{describe(expected, article=True, unit=True)}, got "
                              f"{_type_words(raw)}")
            return None
        if isinstance(raw, (int, float)):
            return float(raw)
        try:
            q = parse_quantity(raw)
        except UnitError as exc:
            self.unit_problem(unit, path, raw, exc)
            return None
        if q.dim != expected and not (q.dim == DIMENSIONLESS and expected == DIMENSIONLESS):
            self.problems.add(unit, path, "ML306", f"expected "
                              f"{describe(expected, article=True, unit=True)}, got "
                              f"'{raw}' ({describe(q.dim, article=True, unit=True)})")
            return None
        return q.value

    def unit_problem(self, unit: _Unit, path: JsonPath, raw: str, exc: UnitError) -> None:
        """A unit error, with the caret on the offending unit inside the text."""
        offset = 0
        if exc.offset is not None:
            column = self.text_column(unit, path, raw)
            offset = column - unit.source.mark(path).column + exc.offset
        self.problems.add(unit, path, "ML306", exc.message, hint=exc.hint,
                          column_offset=offset)

    def duration(self, unit: _Unit, raw: Any, path: JsonPath) -> float | None:
        value = self.quantity(unit, raw, _SECOND, path)
        if value is not None and value < 0:
            self.problems.add(unit, path, "ML313", f"a duration cannot be negative "
                              f"({_show(value, _SECOND)})", hint="write a time of 0 s or more")
            return None
        return value

    def contained_path(self, unit: _Unit, raw: str, path: JsonPath, what: str
                       ) -> Path | None:
        problem = path_problem(unit.path.parent / raw)
        if problem is not None and "no such file" not in problem:
            # a NUL byte, a symlink loop, a device or a FIFO: never resolved or opened
            self.problems.add(unit, path, "ML307", f"{what} '{raw}' cannot be read: {problem}",
                              hint="name a regular .yaml file")
            return None
        target = (unit.path.parent / raw).resolve()
        if not target.is_relative_to(self.root_dir):
            self.problems.add(unit, path, "ML308", f"{what} '{raw}' is outside the mission's "
                              f"root folder", hint=f"files a mission uses must stay under "
                              f"{display_path(self.root_dir)}/")
            return None
        if not target.is_file():
            self.problems.add(unit, path, "ML307", f"{what} '{raw}' does not exist",
                              hint=f"paths are relative to the file that names them "
                              f"({display_path(unit.path.parent)}/)")
            return None
        return target

    # ------------------------------------------------------------------ structure
    def collect_events(self, unit: _Unit, scope: str | None = None) -> None:
        for name, spec in (unit.data.get("events") or {}).items():
            text = spec.get("description") if isinstance(spec, dict) else spec
            self.events.setdefault(name, text if isinstance(text, str) else "")
            self.event_origins.setdefault(name, self.origin(unit, ("events", name)))
            if isinstance(spec, dict) and spec.get("ignore"):
                self.pending_ignores.append((unit, name, scope, list(spec["ignore"])))
            if isinstance(spec, dict) and spec.get("only"):
                self.pending_only.append((unit, name, scope, list(spec["only"])))

    def event_ignores(self) -> dict[str, frozenset[str]]:
        """The ``ignore`` lists of the events, resolved (a sub-mission's from its own states)
        and with every child of a listed composite."""
        out: dict[str, set[str]] = {}
        for unit, name, scope, refs in self.pending_ignores:
            for i, ref in enumerate(refs):
                q = self.resolve_ref(unit, ref, scope, ("events", name, "ignore", i))
                if q is not None:
                    out.setdefault(name, set()).update(
                        n for n in self.nodes if n == q or n.startswith(q + "."))
        for unit, name, scope, refs in self.pending_only:
            meant: set[str] = set()
            for i, ref in enumerate(refs):
                q = self.resolve_ref(unit, ref, scope, ("events", name, "only", i))
                if q is not None:
                    meant.update(n for n in self.nodes if n == q or n.startswith(q + "."))
            out.setdefault(name, set()).update(n for n in self.nodes if n not in meant)
        return {k: frozenset(v) for k, v in out.items()}

    def collect_variables(self, unit: _Unit) -> None:
        """The file's ``variables:`` (each a number, a quantity or true/false); a name that
        several files declare must have the same initial value in each (ML317)."""
        if unit.is_broken(("variables",)):
            return
        for name, raw in (unit.data.get("variables") or {}).items():
            path: JsonPath = ("variables", name)
            dim: Dim | None
            ref = _REF.match(raw) if isinstance(raw, str) else None
            if ref is not None:
                param = self.lookup_param(unit, ref.group(1), path)
                if param is None:
                    continue
                raw = param.value if param.dim is None or isinstance(param.value, bool) \
                    or param.flexible else Quantity(float(param.value), param.dim)
            if isinstance(raw, bool):
                value: float | bool = raw
                dim = None
            else:
                try:
                    q = parse_quantity(raw)
                except UnitError as exc:
                    if isinstance(raw, str):
                        self.unit_problem(unit, path, raw, exc)
                    else:
                        self.problems.add(unit, path, "ML317", f"variable '{name}': "
                                          f"{exc.message}")
                    continue
                value, dim = q.value, q.dim
            var = ir.Variable(name, value, "" if dim is None or dim == DIMENSIONLESS
                              else str(dim), self.origin(unit, path))
            old = self.variables.get(name)
            if old is not None and (old.value != var.value or old.unit != var.unit
                                    or isinstance(old.value, bool) != isinstance(value, bool)):
                self.problems.add(unit, path, "ML317", f"variable '{name}' is declared again "
                                  f"with another initial value (first in {old.origin.file}:"
                                  f"{old.origin.line})", hint="declare it once, or give both "
                                  "the same initial value")
                continue
            self.variables[name] = var
            self.variable_dims[name] = dim

    def build_states(self, unit: _Unit, states: Mapping[str, Any], path: JsonPath,
                     parent: str | None, stack: tuple[Path, ...]) -> list[str]:
        names = []
        for short, data in states.items():
            qname = f"{parent}.{short}" if parent else short
            spath = (*path, short)
            node = _Node(qname, short, parent, data if isinstance(data, dict) else {}, unit, spath)
            self.nodes[qname] = node
            names.append(qname)
            if unit.is_broken((*spath, "states")) or unit.is_broken((*spath, "initial")) or \
                    spath in unit.broken or not isinstance(data, dict):
                node.incomplete = True  # the schema problem is reported; the name resolves
                continue
            if "states" in data:
                node.children = self.build_states(unit, data["states"], (*path, short, "states"),
                                                  qname, stack)
                node.initial = self.child_ref(node, data["initial"], (*node.path, "initial"))
            elif "use" in data and not unit.is_broken((*spath, "use")) and \
                    not unit.is_broken((*spath, "with")):
                self.build_use(node, stack)
        return names

    def child_ref(self, node: _Node, name: str, path: JsonPath) -> str | None:
        qname = f"{node.qname}.{name}"
        if qname in node.children:
            return qname
        shorts = [c.rsplit(".", 1)[-1] for c in node.children]
        self.problems.add(node.unit, path, "ML300",
                          f"initial state '{name}' is not a child of '{node.short}'",
                          hint=suggestion_hint(name, shorts, "child states"))
        return None

    def build_use(self, node: _Node, stack: tuple[Path, ...]) -> None:
        node.incomplete = True  # until the sub-mission is bound
        unit = node.unit
        raw = node.data["use"]
        upath = (*node.path, "use")
        target = self.contained_path(unit, raw, upath, what="sub-mission")
        if target is None:
            return
        if target in stack:
            chain = " -> ".join(display_path(p) for p in (*stack, target))
            self.problems.add(unit, upath, "ML309", f"'use: {raw}' makes a cycle: {chain}",
                              hint="a sub-mission cannot use itself, directly or indirectly")
            return
        shown = display_path(target)
        loaded = load_file(target, shown)
        if not loaded.ok:
            self.problems.items.extend(loaded.diagnostics)
            return
        schema_problems = validate_data(loaded.data, loaded.source)
        if schema_problems:
            self.problems.items.extend(schema_problems)
            return
        sub = _Unit(target, shown, loaded.source, loaded.data)  # type: ignore[arg-type]
        for key in ROOT_ONLY_KEYS:
            if key in sub.data:
                self.problems.add(sub, (key,), "ML310", f"'{key}' can only be set in the root "
                                  f"mission, not in a sub-mission bound with 'use'", key=True,
                                  hint=f"move it to {unit.display}")
        bindings = {k: (v, unit, (*node.path, "with", k))
                    for k, v in (node.data.get("with") or {}).items()}
        sub.params = self.params(sub, sub.data.get("params") or {}, ("params",), bindings)
        if shown not in self.files:
            self.files.append(shown)
        self.collect_events(sub, node.qname)
        self.collect_variables(sub)
        node.used_file = shown
        node.children = self.build_states(sub, sub.data["states"], ("states",), node.qname,
                                          (*stack, target))
        node.initial = f"{node.qname}.{sub.data['initial']}"
        node.incomplete = False
        if node.initial not in self.nodes:
            shorts = [c.rsplit(".", 1)[-1] for c in node.children]
            self.problems.add(sub, ("initial",), "ML300", f"initial state "
                              f"'{sub.data['initial']}' is not a state of this sub-mission",
                              hint=suggestion_hint(sub.data["initial"], shorts, "states"))
            node.initial = None

    def resolve_ref(self, unit: _Unit, ref: str, scope: str | None, path: JsonPath,
                    what: str = "state") -> str | None:
        found = self.find_state(ref, scope)
        if isinstance(found, str):
            return found
        if found:  # several candidates
            self.problems.add(unit, path, "ML312", f"'{ref}' is ambiguous: it names "
                              + ", ".join(f"'{c}'" for c in found),
                              hint="write the full dotted path of the state you mean")
            return None
        shorts = {q.rsplit(".", 1)[-1] for q in self.nodes} | set(self.nodes)
        self.problems.add(unit, path, "ML300", f"unknown {what} '{ref}'",
                          hint=suggestion_hint(ref, shorts, "states"))
        return None

    def resolve_target(self, unit: _Unit, ref: str, scope: str | None, path: JsonPath
                       ) -> tuple[str | None, bool]:
        """A transition's or an interrupt's ``to``: a state, or ``STATE.history`` (S27), the
        history of a composite that declares ``history:``. Returns the state and whether it is
        entered through its history. A state that is itself named ``history`` keeps its
        meaning (missions written before history existed)."""
        base, dot, last = ref.rpartition(".")
        if not dot or last != HISTORY_SUFFIX or self.find_state(ref, scope) is not None:
            return self.resolve_ref(unit, ref, scope, path), False
        found = self.resolve_ref(unit, base, scope, path)
        if found is None:
            return None, False
        node = self.nodes[found]
        if "history" not in node.data:
            composite = bool(node.children or "states" in node.data or "use" in node.data)
            if composite:
                hint = (f"add 'history: shallow' (resume its active child) or 'history: "
                        f"deep' (resume its innermost state) to '{node.short}'")
            else:
                hint = f"'{node.short}' has no child states; write 'to: {base}' to enter it"
            self.problems.add(unit, path, "ML318", f"'{ref}' needs a composite state with "
                              f"'history:', and '{node.short}' declares none", hint=hint)
            return None, False
        return found, True

    def find_state(self, ref: str, scope: str | None) -> str | list[str] | None:
        """Lexical lookup: the scope's children, then each enclosing scope, then a unique
        suffix anywhere in the mission."""
        current = scope
        while True:
            candidate = f"{current}.{ref}" if current else ref
            if candidate in self.nodes:
                return candidate
            if current is None:
                break
            current = self.nodes[current].parent
        matches = [q for q in self.nodes if q.endswith("." + ref)]
        if len(matches) == 1:
            return matches[0]
        return matches or None

    def behavior_class(self, name: str, where: tuple[_Unit, JsonPath] | None
                       ) -> type[Behavior] | None:
        if name in self.behavior_classes:
            return self.behavior_classes[name]
        try:
            cls = self.registry.get(name)
        except (UnknownPlugin, PluginLoadError) as exc:
            if where is not None:
                self.problems.add(where[0], where[1], "ML301", exc.message, hint=exc.hint)
            return None
        self.behavior_classes[name] = cls
        return cls

    # ------------------------------------------------------------------ states
    def state(self, node: _Node) -> ir.State | None:
        unit, path = node.unit, node.path
        shape_ok = path not in unit.broken
        # Keys with a schema problem (already reported) are left out; transitions are sorted
        # out one by one below.
        data = {k: v for k, v in node.data.items()
                if k == "transitions" or not unit.is_broken((*path, k))}
        origin = self.origin(unit, path)
        behavior_name = data.get("behavior") if shape_ok else None
        params: Mapping[str, Any] = ir.EMPTY
        outcomes: tuple[str, ...] = ()
        failures: tuple[str, ...] = ()
        if behavior_name is not None:
            cls = self.behavior_class(behavior_name, (unit, (*path, "behavior")))
            if cls is not None:
                if "with" in data or "with" not in node.data:  # a broken 'with' is skipped
                    params = self.behavior_params(cls, data.get("with") or {}, unit, path)
                outcomes = outcomes_of(cls)
                failures = (*cls.failure_outcomes, "error")
        if "final" in data:
            kind = ir.StateKind.FINAL
        elif node.children or "states" in data or "use" in data:
            kind = ir.StateKind.COMPOSITE
            finals = {self.nodes[c].data.get("final") for c in node.children}
            outcomes = tuple(o for o, f in ((ir.COMPOSITE_DONE, "success"),
                                            (ir.COMPOSITE_FAILED, "failure")) if f in finals)
            failures = (ir.COMPOSITE_FAILED,) if "failure" in finals else ()
        else:
            kind = ir.StateKind.SIMPLE
        items = data.get("transitions")
        transitions: tuple[ir.Transition, ...] = ()
        if isinstance(items, list):
            transitions = tuple(
                t for i, item in enumerate(items)
                if isinstance(item, dict) and (*path, "transitions", i) not in unit.broken
                and (t := self.transition(node, i, item, kind, behavior_name, outcomes))
                is not None
            )
        return ir.State(
            name=node.qname,
            short_name=node.short,
            parent=node.parent,
            kind=kind,
            behavior=behavior_name,
            params=params,
            outcomes=outcomes,
            failure_outcomes=failures,
            enter=self.actions_at(unit, data, (*path, "enter")),
            exit=self.actions_at(unit, data, (*path, "exit")),
            transitions=transitions,
            children=tuple(node.children),
            initial=node.initial,
            final=ir.FinalKind(data["final"]) if data.get("final") in FINAL_KINDS else None,
            used_file=node.used_file,
            description=data.get("description", ""),
            origin=origin,
            history=self.history_kind(node, data, kind),
        )

    def history_kind(self, node: _Node, data: Mapping[str, Any], kind: ir.StateKind
                     ) -> ir.HistoryKind | None:
        raw = data.get("history")
        if raw is None:
            return None
        if kind is not ir.StateKind.COMPOSITE:
            self.problems.add(node.unit, (*node.path, "history"), "ML318",
                              f"state '{node.short}' has no child states to remember",
                              hint="history: belongs on a composite state (states: or use:)")
            return None
        return ir.HistoryKind(raw)

    def behavior_params(self, cls: type[Behavior], given: Mapping[str, Any], unit: _Unit,
                        path: JsonPath) -> Mapping[str, Any]:
        schema = cls.params_schema
        props: Mapping[str, Any] = schema.get("properties", {})
        closed = schema.get("additionalProperties", True) is False
        out: dict[str, Any] = {}
        wpath = (*path, "with")
        for key, raw in given.items():
            kpath = (*wpath, key)
            prop = props.get(key)
            if prop is None:
                if closed:
                    self.problems.add(unit, kpath, "ML302",
                                      f"behavior '{cls.name}' has no param '{key}'",
                                      hint=suggestion_hint(key, props, "params"), key=True)
                else:
                    out[key] = self.substitute(unit, raw, kpath)
                continue
            value = self.behavior_value(cls, key, prop, raw, unit, kpath)
            if value is not _Missing:
                out[key] = value
        for key in schema.get("required", ()):
            if key not in given:
                self.problems.add(unit, wpath if wpath in unit.source.values else path, "ML302",
                                  f"behavior '{cls.name}' needs the param '{key}'",
                                  hint=_param_doc(props.get(key, {})))
        for key, prop in props.items():
            if key not in out and key not in given and "default" in prop:
                default = prop["default"]
                if UNIT_KEYWORD in prop:
                    try:
                        default = parse_quantity(default).value
                    except UnitError:
                        pass  # check_behavior reports bad defaults to the plugin's author
                out[key] = default
        return ir.frozen_map(out)

    def behavior_value(self, cls: type[Behavior], key: str, prop: Mapping[str, Any], raw: Any,
                       unit: _Unit, path: JsonPath) -> Any:
        if UNIT_KEYWORD in prop:
            _, dim = _parse_unit(prop[UNIT_KEYWORD])
            before = len(self.problems.items)
            value = self.quantity(unit, raw, dim, path)
            if value is None:
                for i in range(before, len(self.problems.items)):
                    d = self.problems.items[i]
                    self.problems.items[i] = Diagnostic(
                        d.file, d.line, d.column, d.code,
                        f"param '{key}' of behavior '{cls.name}': {d.message}", d.path,
                        d.hint, d.severity, d.source_line)
                return _Missing
            number: Mapping[str, Any] = next(
                (b for b in prop.get("anyOf", ()) if b.get("type") == "number"), {})
            for bound, op, word in (("minimum", float.__lt__, "at least"),
                                    ("exclusiveMinimum", float.__le__, "more than"),
                                    ("maximum", float.__gt__, "at most"),
                                    ("exclusiveMaximum", float.__ge__, "less than")):
                if bound in number and op(float(value), float(number[bound])):
                    self.problems.add(unit, path, "ML302",
                                      f"param '{key}' of behavior '{cls.name}' must be {word} "
                                      f"{_show(number[bound], dim)}, got {_show(value, dim)}",
                                      hint=_param_doc(prop))
                    return _Missing
            return value
        value = self.substitute(unit, raw, path)
        if value is _Missing:
            return _Missing
        for error in _prop_checker(cls, key).errors(value):
            self.problems.add(unit, (*path, *error.absolute_path), "ML302",
                              f"param '{key}' of behavior '{cls.name}': "
                              f"{_schema_message(error)}", hint=_param_doc(prop))
            return _Missing
        return value

    # ------------------------------------------------------------------ transitions
    def transition(self, node: _Node, index: int, original: Mapping[str, Any],
                   kind: ir.StateKind, behavior: str | None, outcomes: tuple[str, ...]
                   ) -> ir.Transition | None:
        unit = node.unit
        path = (*node.path, "transitions", index)
        # Keys with a schema problem (already reported) are skipped; the rest is still checked.
        data = {k: v for k, v in original.items() if not unit.is_broken((*path, k))}
        ok = len(data) == len(original)
        target, history = None, False
        if "to" in data:
            target, history = self.resolve_target(unit, data["to"], node.parent, (*path, "to"))
        ok &= target is not None
        event = data.get("event")
        if event is not None and not self.check_event(unit, event, (*path, "event")):
            ok = False
        outcome = data.get("outcome")
        unknown = behavior is not None and behavior not in self.behavior_classes
        if outcome is not None and outcome not in outcomes and outcome != "error" and \
                not unknown and not node.suspect():
            ok = False
            if kind is ir.StateKind.COMPOSITE:
                hint = ("a composite state finishes with 'done' when a child 'final: success' "
                        "state is reached and 'failed' for 'final: failure'")
                msg = f"composite state '{node.short}' cannot finish with outcome '{outcome}'"
            elif behavior is None:
                msg = f"state '{node.short}' runs no behavior, so it has no outcome '{outcome}'"
                hint = "use event, when or after, or give the state a behavior"
            else:
                msg = f"behavior '{behavior}' has no outcome '{outcome}'"
                hint = suggestion_hint(outcome, outcomes, "outcomes")
            self.problems.add(unit, (*path, "outcome"), "ML303", msg, hint=hint)
        guard = None
        if "when" in data:
            guard = self.guard(unit, data["when"], (*path, "when"), node.parent)
            ok &= guard is not None
        after_s = None
        if "after" in data:
            after_s = self.duration(unit, data["after"], (*path, "after"))
            ok &= after_s is not None
        retry = None
        if "retry" in data:
            r = data["retry"]
            max_raw = self.substitute(unit, r["max"], (*path, "retry", "max"))
            then = self.resolve_ref(unit, r["then"], node.parent, (*path, "retry", "then"))
            if max_raw is _Missing or then is None:
                ok = False
            elif isinstance(max_raw, bool) or not isinstance(max_raw, int) or max_raw < 1:
                via = f"{r['max']} = " if isinstance(r["max"], str) else ""
                self.problems.add(unit, (*path, "retry", "max"), "ML314",
                                  f"retry.max must be a whole number of at least 1, got "
                                  f"{via}{max_raw!r}")
                ok = False
            else:
                retry = ir.Retry(max_raw, then)
        actions = self.actions_at(unit, data, (*path, "do"))
        if not ok or target is None:
            return None
        trigger = next(ir.TriggerKind(k) for k in ("event", "outcome", "after", "when")
                       if k in data)
        return ir.Transition(
            source=node.qname, index=index, trigger=trigger, target=target, event=event,
            outcome=outcome, guard=guard, after_s=after_s, actions=actions,
            recovery=bool(data.get("recovery", False)), retry=retry,
            description=data.get("description", ""), origin=self.origin(unit, path),
            history=history,
        )

    def interrupt(self, unit: _Unit, index: int, original: Mapping[str, Any]
                  ) -> ir.Interrupt | None:
        path = ("interrupts", index)
        data = {k: v for k, v in original.items() if not unit.is_broken((*path, k))}
        target, history = None, False
        if "to" in data:
            target, history = self.resolve_target(unit, data["to"], None, (*path, "to"))
        guard = None
        ok = target is not None and len(data) == len(original)
        if "when" in data:
            guard = self.guard(unit, data["when"], (*path, "when"), None)
            ok &= guard is not None
        event = data.get("event")
        if event is not None:
            ok &= self.check_event(unit, event, (*path, "event"))
        excepted: set[str] = set()
        for i, name in enumerate(data.get("except") or ()):
            q = self.resolve_ref(unit, name, None, (*path, "except", i))
            if q is None:
                ok = False
                continue
            excepted.update(n for n in self.nodes if n == q or n.startswith(q + "."))
        actions = self.actions_at(unit, data, (*path, "do"))
        if not ok or target is None:
            return None
        return ir.Interrupt(index, target, guard, event, frozenset(excepted), actions,
                            data.get("description", ""), self.origin(unit, path),
                            resume=bool(data.get("resume", False)), history=history)

    def check_event(self, unit: _Unit, event: str, path: JsonPath) -> bool:
        if event in self.events:
            return True
        declared = [e for e in self.events if e != ir.ABORT_EVENT]
        self.problems.add(unit, path, "ML304", f"event '{event}' is not declared",
                          hint=suggestion_hint(event, declared, "events") +
                          " Declare it under 'events:'.")
        return False

    def guard(self, unit: _Unit, text: str, path: JsonPath, scope: str | None
              ) -> ir.Guard | None:
        params = {k: v.for_guard() for k, v in unit.params.items()}
        self.params_used.update((unit.display, m) for m in _GUARD_PARAM.findall(text))
        column = self.text_column(unit, path, text)
        try:
            parsed = parse_guard(text)
        except GuardError as exc:
            self.guard_problem(unit, path, exc, column)
            return None

        ambiguous: dict[str, list[str]] = {}

        def resolve_state(name: str) -> str | None:
            found = self.find_state(name, scope)
            if isinstance(found, list):
                ambiguous[name] = found
            return found if isinstance(found, str) else None

        checked, errors = check_guard(parsed, signals=self.catalogue, params=params,
                                      resolve_state=resolve_state)
        for err in errors:
            names = [n for n in ambiguous if f"'{n}'" in err.message]
            if err.code == "ML407" and names:  # known, but more than one state has that name
                err = GuardError("ML312", f"'{names[0]}' is ambiguous in in_state(): it names "
                                 + ", ".join(f"'{c}'" for c in ambiguous[names[0]]), err.offset,
                                 "write the full dotted path of the state you mean")
            self.guard_problem(unit, path, err, column)
        if errors or checked is None:
            return None
        self.signals_used.update(checked.signals_used)
        return ir.Guard(text, checked.evaluate, checked.hold_s, checked.signals_used,
                        checked.states_used, self.origin(unit, path))

    def guard_problem(self, unit: _Unit, path: JsonPath, exc: GuardError, column: int) -> None:
        m = unit.source.mark(path)
        self.problems.items.append(Diagnostic(unit.display, m.line, column + exc.offset,
                                              exc.code, f"in guard: {exc.message}", path,
                                              exc.hint, source_line=unit.source.line_text(m.line)))

    def text_column(self, unit: _Unit, path: JsonPath, text: str) -> int:
        """Column where the first character of a scalar's text stands (quotes skipped)."""
        m = unit.source.mark(path)
        line = unit.source.line_text(m.line) or ""
        at = line[m.column - 1:]
        if at.startswith(text):
            return m.column
        if at[:1] in "'\"" and at[1:].startswith(text):
            return m.column + 1
        found = line.find(text)
        return found + 1 if found >= 0 else m.column

    def actions_at(self, unit: _Unit, data: Mapping[str, Any], path: JsonPath
                   ) -> tuple[ir.Action, ...]:
        if unit.is_broken(path):
            return ()
        return self.action_list(unit, data.get(str(path[-1])), path)

    def action_list(self, unit: _Unit, items: Sequence[Any] | None, path: JsonPath
                    ) -> tuple[ir.Action, ...]:
        out = []
        registry = actions()
        for i, item in enumerate(items or ()):
            ipath = (*path, i)
            if isinstance(item, str):
                name, arg, has_arg = item, None, False
            else:
                name, arg = next(iter(item.items()))
                has_arg = True
            try:
                spec = registry.get(name)
            except (UnknownPlugin, PluginLoadError) as exc:
                self.problems.add(unit, ipath, "ML315", exc.message, hint=exc.hint)
                continue
            arg = self.substitute(unit, arg, (*ipath, name)) if has_arg else None
            if arg is _Missing or not self.check_action(unit, spec, arg, has_arg, ipath):
                continue
            if spec.compile is not None:
                try:
                    arg = spec.compile(arg)
                except (ValueError, UnitError) as exc:
                    self.problems.add(unit, (*ipath, name), "ML315",
                                      f"action '{name}': {getattr(exc, 'message', exc)}",
                                      hint=getattr(exc, "hint", None))
                    continue
            out.append(ir.Action(name, arg, self.origin(unit, ipath)))
        return tuple(out)

    def check_action(self, unit: _Unit, spec: ActionSpec, arg: Any, has_arg: bool,
                     path: JsonPath) -> bool:
        if spec.args_schema is None:
            if has_arg and arg is not None:
                self.problems.add(unit, path, "ML315", f"action '{spec.name}' takes no argument",
                                  hint=f"write '- {spec.name}'")
                return False
            return True
        if not has_arg:
            self.problems.add(unit, path, "ML315", f"action '{spec.name}' needs an argument",
                              hint=f"e.g. '{spec.examples[0]}'" if spec.examples else spec.doc)
            return False
        for error in _action_checker(spec.name, spec.args_schema).errors(arg):
            self.problems.add(unit, (*path, spec.name), "ML315",
                              f"action '{spec.name}': {_schema_message(error)}",
                              hint=f"e.g. '{spec.examples[0]}'" if spec.examples else None)
            return False
        if spec.refers_to == "event":
            return self.check_event(unit, arg, (*path, spec.name))
        if spec.refers_to == "variable":
            return self.check_variables(unit, spec.name, arg, (*path, spec.name))
        return True

    def check_variables(self, unit: _Unit, action: str, arg: Any, path: JsonPath) -> bool:
        """``set``: each name declared and each value of its variable's type and unit
        (converted to SI in place); ``clear``: each name declared."""
        names = [arg] if isinstance(arg, str) else list(arg)
        ok = True
        for i, name in enumerate(names):
            key_path = (*path, name) if action == "set" else \
                (path if isinstance(arg, str) else (*path, i))
            if name not in self.variables:
                self.problems.add(unit, key_path, "ML317", f"no variable '{name}'",
                                  key=action == "set",
                                  hint=suggestion_hint(name, self.variables, "variables")
                                  if self.variables else "declare it under 'variables:' at "
                                  "the top of the mission")
                ok = False
                continue
            if action != "set":
                continue
            raw, dim = arg[name], self.variable_dims[name]
            if isinstance(raw, str) and _is_expression(raw):
                value = self.value_expression(unit, raw, name, dim, key_path)
                if value is None:
                    ok = False
                else:
                    arg[name] = value
                continue
            if dim is None:
                if not isinstance(raw, bool):
                    self.problems.add(unit, key_path, "ML317", f"variable '{name}' is true or "
                                      f"false, got {_type_words(raw)}")
                    ok = False
                continue
            number = self.quantity(unit, raw, dim, key_path)
            if number is None:
                ok = False
            else:
                arg[name] = number
        return ok

    def value_expression(self, unit: _Unit, text: str, name: str, dim: Dim | None,
                         path: JsonPath) -> CheckedValue | None:
        """A ``set`` value written as an expression (``var.count + 1``), type- and
        unit-checked against the variable it sets."""
        params = {k: v.for_guard() for k, v in unit.params.items()}
        self.params_used.update((unit.display, m) for m in _GUARD_PARAM.findall(text))
        checked, errors = check_value(text, signals=self.catalogue, params=params)
        column = self.text_column(unit, path, text)
        for err in errors:
            self.guard_problem(unit, path, err, column)
        if checked is None:
            return None
        if dim is None and not checked.is_bool:
            self.problems.add(unit, path, "ML317", f"variable '{name}' is true or false; "
                              f"'{text}' is a number")
            return None
        if dim is not None and (checked.is_bool or (checked.dim is not None
                                                    and checked.dim != dim)):
            what = "true or false" if checked.is_bool or checked.dim is None \
                else describe(checked.dim, article=True, unit=True)
            self.problems.add(unit, path, "ML317", f"variable '{name}' is "
                              f"{describe(dim, article=True, unit=True)}; '{text}' is {what}")
            return None
        self.signals_used.update(checked.signals_used)
        return checked


class _MissingType:
    def __repr__(self) -> str:
        return "<missing>"


_Missing: Any = _MissingType()


_ACTION_CHECKERS: dict[str, ValueChecker] = {}


def _action_checker(name: str, schema: Mapping[str, Any]) -> ValueChecker:
    checker = _ACTION_CHECKERS.get(name)
    if checker is None or checker.schema != schema:
        checker = _ACTION_CHECKERS[name] = ValueChecker(schema)
    return checker


@cache
def _prop_checker(cls: type[Behavior], key: str) -> ValueChecker:
    return ValueChecker(cls.params_schema["properties"][key])


def _schema_message(error: Any) -> str:
    if error.validator == "enum":
        return "expected one of " + ", ".join(repr(v) for v in error.validator_value) + \
            f", got {error.instance!r}"
    if error.validator == "type":
        return f"expected {error.validator_value}, got {_type_words(error.instance)}"
    return str(error.message)


def _param_doc(prop: Mapping[str, Any]) -> str | None:
    doc = prop.get("description")
    if not doc:
        return None
    default = prop.get("default")
    if default is None:
        return str(doc)
    unit = prop.get(UNIT_KEYWORD)
    if unit and isinstance(default, (int, float)) and not isinstance(default, bool):
        default = f"{default:g} {unit}"
    return f"{doc} (default {default})"


def _type_words(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value}"
    if isinstance(value, str):
        return f"the text '{value}'"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return "null" if value is None else type(value).__name__


def _what(value: ParamValue) -> str:
    if value.dim is None:
        return _type_words(value.value)
    return describe(value.dim, article=True, unit=True)


def _show(value: float, dim: Dim | None) -> str:
    if dim is None or dim == DIMENSIONLESS:
        return f"{value:g}"
    return f"{value:g} {dim}"
