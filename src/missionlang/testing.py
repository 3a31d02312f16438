"""A conformance checker for behavior plugins, to run in a plugin's own tests.

``check_behavior(cls)`` returns every way a behavior class breaks the contract of
:mod:`missionlang.behavior` (empty when it conforms); ``assert_behavior_conforms(cls)`` raises
AssertionError listing them. It checks the declarations the compiler and the editors rely on
(name, summary, a closed Draft 2020-12 params schema with a description per param, units and
defaults the compiler can convert, outcomes, signals, the lifecycle signatures), then makes a
smoke run on a virtual clock: start with the defaults in SI, step every 20 ms for one second or
until an outcome, stop as if preempted, and checks what came back the way the interpreter will
(an outcome it declares, finite commands). A plugin's faults become problems with the exception
text; nothing a plugin does escapes the checker. It plays the role Gymnasium's
``utils/env_checker.py`` plays for environments.

It imports only the behavior contract, ``signals`` and ``units`` (and jsonschema, lazily); it
must not import the registry, the compiler, the interpreter, the runner, the CLI or the
built-in behaviors package, so a plugin's tests stay fast and test the plugin alone.
"""

from __future__ import annotations

import copy
import inspect
import json
import math
import numbers
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from missionlang.behavior import (
    ERROR_OUTCOME,
    UNIT_KEYWORD,
    Behavior,
    Status,
    StepResult,
    StopReason,
)
from missionlang.signals import STANDARD_SIGNALS, SignalSpec, SignalType
from missionlang.units import UnitError, convert, describe, parse_quantity, parse_unit

__all__ = ["DT_S", "SMOKE_DURATION_S", "SMOKE_STATE", "assert_behavior_conforms",
           "check_behavior"]

DT_S = 0.02
SMOKE_DURATION_S = 1.0
SMOKE_STATE = "smoke_run"  # the state name ctx.state reports during the smoke run

# Zero is the plausible value of most standard signals (at the origin, at rest, no force), but
# an empty battery, a zero thrust gain or a disarmed drone out of SDK mode would be a fault
# scenario rather than the nominal one a smoke run should exercise.
_NOMINAL_SIGNALS: Mapping[str, Any] = MappingProxyType({
    "battery.percent": 100.0,
    "battery.voltage": 16.8,
    "estimator.thrust_gain": 1.0,
    "autopilot.sdk_mode": True,
    "autopilot.armed": True,
    "arm.powered": True,
    "gripper.engaged": False,
})
_ZERO = {SignalType.FLOAT: 0.0, SignalType.INT: 0, SignalType.BOOL: False,
         SignalType.RECORDS: ()}

# The interpreter calls the lifecycle positionally with these arguments (after self).
_SIGNATURES: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "start": ("ctx", "params", "t"),
    "step": ("ctx", "t"),
    "stop": ("reason",),
})

_BOUNDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")


def check_behavior(cls: type[Behavior], *, params: Mapping[str, Any] | None = None,
                   signals: Mapping[str, Any] | None = None) -> list[str]:
    """Every way ``cls`` breaks the behavior contract, as readable lines; empty if it conforms.

    ``params`` are written as in a mission's ``with:`` block (``{"duration": "2 s"}``) and
    override the defaults in the smoke run; required params without a default need one here
    (or ``examples`` in their schema). ``signals`` override the plausible standard values the
    smoke run's context exposes, and give values to non-standard signals the behavior reads.
    """
    problems: list[str] = []
    try:
        _check(cls, params or {}, signals or {}, problems)
    except Exception as exc:  # an odd class must not crash a plugin author's test run
        problems.append(f"the checker stopped on an unexpected error: {_exc_text(exc)}")
    return problems


def assert_behavior_conforms(cls: type[Behavior], *, params: Mapping[str, Any] | None = None,
                             signals: Mapping[str, Any] | None = None) -> None:
    """Raise AssertionError listing every problem :func:`check_behavior` finds in ``cls``."""
    problems = check_behavior(cls, params=params, signals=signals)
    if problems:
        label = getattr(cls, "__qualname__", repr(cls))
        name = getattr(cls, "name", None)
        if isinstance(name, str) and name:
            label = f"{label} ('{name}')"
        listing = "\n".join(f"  - {p}" for p in problems)
        raise AssertionError(f"behavior {label} does not conform:\n{listing}")


# ---------------------------------------------------------------------------- declarations


def _check(cls: Any, params: Mapping[str, Any], signals: Mapping[str, Any],
           problems: list[str]) -> None:
    if not (isinstance(cls, type) and issubclass(cls, Behavior)):
        problems.append(f"{cls!r} is not a subclass of missionlang.behavior.Behavior")
        return
    name = cls.name
    if not isinstance(name, str) or not name.isidentifier():
        problems.append(f"name must be an identifier (what missions write after 'behavior:'), "
                        f"got {name!r}")
    summary = cls.summary
    if not isinstance(summary, str) or not summary.strip():
        problems.append("summary must be a non-empty line (shown by 'missionlang behaviors')")
    elif "\n" in summary.strip():
        problems.append("summary must be one line; put longer documentation in the docstring")

    smoke_params = _check_params(cls.params_schema, params, problems)
    success = _names(cls, "success_outcomes", problems)
    failure = _names(cls, "failure_outcomes", problems)
    _check_outcomes(success, failure, problems)
    reads = _names(cls, "reads", problems, outcome=False)
    for signal in reads:
        try:
            SignalSpec(signal, SignalType.FLOAT)
        except ValueError as exc:
            problems.append(f"reads: {exc}")
    _check_publishes(cls.publishes, problems)
    if not isinstance(cls.can_block, bool):
        problems.append(f"can_block must be True or False, got {cls.can_block!r}")
    elif cls.can_block is False and not success and not failure:
        problems.append("can_block is False but no outcome is declared, so it can never end")

    signatures_ok = all([_check_signature(cls, method, problems) for method in _SIGNATURES])
    try:
        cls()
    except Exception as exc:
        problems.append(f"{cls.__name__}() failed (a behavior must be instantiable without "
                        f"arguments): {_exc_text(exc)}")
        return
    if not signatures_ok or smoke_params is None:
        return
    contract = _Contract(
        outcomes=frozenset((*success, *failure, ERROR_OUTCOME)), reads=frozenset(reads),
        publishes={s.name: s for s in _specs(cls.publishes)})
    values = _signal_values(reads, signals)
    first = _smoke_run(cls, smoke_params, values, contract, problems)
    if first is None:
        return
    second = _smoke_run(cls, smoke_params, values, contract, [])
    if second is not None and second != first:
        at = next((a[0] for a, b in zip(first, second, strict=False) if a != b),
                  min(len(first), len(second)) * DT_S)
        problems.append(f"two smoke runs with the same inputs differ from t={at:g} s: a behavior "
                        "must be deterministic (no clock, no unseeded randomness, no state "
                        "shared between instances)")


def _check_params(schema: Any, given: Mapping[str, Any], problems: list[str]
                  ) -> dict[str, Any] | None:
    """Check the params schema; return the smoke run's params in SI, or None if unusable."""
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import SchemaError

    if not isinstance(schema, dict):
        problems.append(f"params_schema must be a dict (a JSON Schema), got "
                        f"{type(schema).__name__}")
        return None
    try:
        # The schema is printed for editors by 'missionlang schema --with-behaviors', so it has
        # to be plain JSON data; the round trip also gives the validators JSON types to check.
        schema = json.loads(json.dumps(schema, allow_nan=False))
    except (TypeError, ValueError) as exc:
        problems.append(f"params_schema must be plain JSON data: {exc}")
        return None
    try:
        Draft202012Validator.check_schema(schema)
    except SchemaError as exc:
        problems.append(f"params_schema is not a valid Draft 2020-12 schema: {exc.message} "
                        f"(at {exc.json_path})")
        return None
    usable = True
    if schema.get("type") != "object":
        problems.append("params_schema must have \"type\": \"object\"")
        usable = False
    if schema.get("additionalProperties", True) is not False:
        problems.append("params_schema must set \"additionalProperties\": false, so a "
                        "misspelt param is an error (use missionlang.behavior.params_object)")
    props = schema.get("properties", {})
    if not isinstance(props, dict):
        return None
    required = schema.get("required", [])
    for key in required:
        if key not in props:
            problems.append(f"params_schema requires '{key}', which is not in its properties")
            usable = False
    for key in given:
        if key not in props:
            problems.append(f"check_behavior(params=...) names '{key}', which is not a param")
            usable = False
    smoke: dict[str, Any] = {}
    for key, prop in props.items():
        if not isinstance(prop, dict):
            problems.append(f"param '{key}': its schema must be an object")
            usable = False
            continue
        doc = prop.get("description")
        if not isinstance(doc, str) or not doc.strip():
            problems.append(f"param '{key}' has no description (editors and "
                            "'missionlang behaviors' show it)")
        if UNIT_KEYWORD in prop:
            value = _check_quantity(key, prop, given, key in required, problems)
        else:
            value = _check_plain(key, prop, schema, given, key in required, problems)
        if value is _UNUSABLE:
            usable = False
        elif value is not _ABSENT:
            smoke[key] = value
    return smoke if usable else None


class _Marker:
    def __init__(self, text: str) -> None:
        self._text = text

    def __repr__(self) -> str:
        return self._text


_ABSENT: Any = _Marker("<absent>")  # an optional param without default: the behavior gets none
_UNUSABLE: Any = _Marker("<unusable>")  # no value the smoke run could pass


def _check_quantity(key: str, prop: dict[str, Any], given: Mapping[str, Any], required: bool,
                    problems: list[str]) -> Any:
    unit = prop[UNIT_KEYWORD]
    where = f"param '{key}'"
    if not isinstance(unit, str):
        problems.append(f"{where}: {UNIT_KEYWORD} must be a unit string, got {unit!r}")
        return _UNUSABLE
    try:
        scale, dim = parse_unit(unit)
    except UnitError as exc:
        problems.append(f"{where}: unit '{unit}' is not one missionlang knows: {exc}")
        return _UNUSABLE
    bounds = _quantity_bounds(prop)
    si = str(dim)
    si_default: float | None = None
    if "default" in prop:
        default = prop["default"]
        try:
            quantity = parse_quantity(default)
        except UnitError as exc:
            problems.append(f"{where}: default {default!r} is not a quantity: {exc}")
            return _UNUSABLE
        bare = not isinstance(default, str) or quantity.dim.is_dimensionless()
        if not bare and quantity.dim != dim:
            problems.append(f"{where}: default {default!r} is "
                            f"{describe(quantity.dim, article=True, unit=True)}, but the unit "
                            f"'{unit}' is {describe(dim, article=True, unit=True)}")
            return _UNUSABLE
        if bare and scale != 1.0 and quantity.value != 0:
            # The compiler reads a bare number as SI, so 5 with unit 'cm' would mean 5 m.
            problems.append(f"{where}: default {default!r} is a bare number, which is read as "
                            f"SI ({quantity.value:g} {si}), not in '{unit}'; write it as "
                            f"'{default} {unit}' or in {si}")
        broken = _violated(quantity.value, bounds)
        if broken is not None:
            problems.append(f"{where}: default {default!r} ({quantity.value:g} {si}) is out of "
                            f"range: it must be {broken}")
            return _UNUSABLE
        si_default = quantity.value
    if key in given:
        try:
            value = convert(given[key], dim)
        except UnitError as exc:
            problems.append(f"check_behavior(params=...): '{key}': {exc}")
            return _UNUSABLE
        return value
    if si_default is not None:
        return si_default
    if not required:
        return _ABSENT
    for candidate in _candidates(prop, bounds):
        if _violated(candidate, bounds) is None:
            return candidate
    problems.append(f"{where} is required and has no default, and no value in its range was "
                    "found for the smoke run: pass check_behavior(params=...)")
    return _UNUSABLE


def _quantity_bounds(prop: Mapping[str, Any]) -> dict[str, float]:
    """Range keywords of a quantity param: on the param itself or on its number branch."""
    found: dict[str, float] = {}
    branches = [prop, *(b for b in prop.get("anyOf", ()) if isinstance(b, dict)
                        and b.get("type") in ("number", "integer"))]
    for branch in branches:
        for bound in _BOUNDS:
            value = branch.get(bound)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                found.setdefault(bound, float(value))
    return found


def _violated(value: float, bounds: Mapping[str, float]) -> str | None:
    checks = (("minimum", float.__ge__, ">="), ("exclusiveMinimum", float.__gt__, ">"),
              ("maximum", float.__le__, "<="), ("exclusiveMaximum", float.__lt__, "<"))
    for bound, ok, sign in checks:
        if bound in bounds and not ok(float(value), bounds[bound]):
            return f"{sign} {bounds[bound]:g}"
    return None


def _candidates(prop: Mapping[str, Any], bounds: Mapping[str, float]) -> Iterator[float]:
    for example in prop.get("examples", ()):
        try:
            yield parse_quantity(example).value
        except UnitError:
            continue
    # 1 is a plausible magnitude for most SI quantities (1 s, 1 m, 1 N); then the bounds.
    yield 1.0
    lo = bounds.get("minimum", bounds.get("exclusiveMinimum"))
    hi = bounds.get("maximum", bounds.get("exclusiveMaximum"))
    if lo is not None and hi is not None:
        yield (lo + hi) / 2
    if "minimum" in bounds:
        yield bounds["minimum"]
    if "maximum" in bounds:
        yield bounds["maximum"]
    if lo is not None:
        yield lo + 1.0
    if hi is not None:
        yield hi - 1.0
    yield 0.0


def _check_plain(key: str, prop: dict[str, Any], root: Mapping[str, Any],
                 given: Mapping[str, Any], required: bool, problems: list[str]) -> Any:
    from jsonschema import Draft202012Validator

    where = f"param '{key}'"
    sub = dict(prop)
    if "$defs" in root and "$defs" not in sub:
        sub["$defs"] = root["$defs"]  # so a "$ref": "#/$defs/..." in the param still resolves
    validator = Draft202012Validator(sub)

    def invalid(value: Any) -> str | None:
        error = next(iter(validator.iter_errors(value)), None)
        return None if error is None else str(error.message)

    if "default" in prop:
        message = invalid(prop["default"])
        if message is not None:
            problems.append(f"{where}: default {prop['default']!r} does not match its own "
                            f"schema: {message}")
            return _UNUSABLE
    if key in given:
        message = invalid(given[key])
        if message is not None:
            problems.append(f"check_behavior(params=...): '{key}': {message}")
            return _UNUSABLE
        return copy.deepcopy(given[key])
    if "default" in prop:
        return copy.deepcopy(prop["default"])
    if not required:
        return _ABSENT
    choices = [*prop.get("examples", ())]
    if "const" in prop:
        choices.append(prop["const"])
    choices.extend(prop.get("enum", ()))
    if prop.get("type") == "boolean":
        choices.append(False)
    for choice in choices:
        if invalid(choice) is None:
            return copy.deepcopy(choice)
    problems.append(f"{where} is required and has no default: give its schema \"examples\" or "
                    "pass check_behavior(params=...) so the smoke run can start it")
    return _UNUSABLE


def _names(cls: Any, attr: str, problems: list[str], *, outcome: bool = True
           ) -> tuple[str, ...]:
    value = getattr(cls, attr)
    if isinstance(value, str) or not isinstance(value, (tuple, list)):
        # ("done") is a string, not a tuple: a classic slip that would declare 'd', 'o', ...
        problems.append(f"{attr} must be a tuple of names, got {value!r}"
                        + (f"; write ({value!r},)" if isinstance(value, str) else ""))
        return ()
    seen: list[str] = []
    for item in value:
        if not isinstance(item, str):
            problems.append(f"{attr}: {item!r} is not a string")
        elif outcome and not item.isidentifier():
            problems.append(f"{attr}: '{item}' is not an identifier")
        elif item in seen:
            problems.append(f"{attr}: '{item}' is declared twice")
        else:
            seen.append(item)
    return tuple(seen)


def _check_outcomes(success: tuple[str, ...], failure: tuple[str, ...],
                    problems: list[str]) -> None:
    overlap = sorted(set(success) & set(failure))
    if overlap:
        problems.append(f"outcomes {overlap} are declared both as success and as failure")
    for outcome in (*success, *failure):
        if outcome == ERROR_OUTCOME:
            problems.append(f"'{ERROR_OUTCOME}' must not be declared: every behavior can end "
                            "with it (the interpreter yields it when a behavior faults)")
        elif outcome == Status.RUNNING.value:
            # Status is a str enum, so an outcome "running" would equal Status.RUNNING.
            problems.append(f"'{outcome}' cannot be an outcome: it is the RUNNING status")


def _check_publishes(publishes: Any, problems: list[str]) -> None:
    if isinstance(publishes, str) or not isinstance(publishes, (tuple, list)):
        problems.append(f"publishes must be a tuple of SignalSpec, got {publishes!r}")
        return
    specs = []
    for item in publishes:
        if isinstance(item, SignalSpec):
            specs.append(item)
        else:
            problems.append(f"publishes: {item!r} is not a missionlang.signals.SignalSpec")
    names = [spec.name for spec in specs]
    for name in sorted({n for n in names if names.count(n) > 1}):
        problems.append(f"publishes: '{name}' is declared twice")
    try:
        STANDARD_SIGNALS.merge(specs)
    except ValueError as exc:
        problems.append(f"publishes: {exc}")


def _check_signature(cls: type[Behavior], method: str, problems: list[str]) -> bool:
    documented = f"{method}(self, {', '.join(_SIGNATURES[method])})"
    raw = inspect.getattr_static(cls, method, None)
    if isinstance(raw, (staticmethod, classmethod)):
        problems.append(f"{method} must be a plain method {documented}, not a "
                        f"{type(raw).__name__}")
        return False
    func = getattr(cls, method, None)
    if not callable(func):
        problems.append(f"{method} must be a method {documented}")
        return False
    if inspect.iscoroutinefunction(func) or inspect.isgeneratorfunction(func):
        problems.append(f"{method} must be a plain function {documented}; the interpreter calls "
                        "it synchronously inside a tick")
        return False
    try:
        signature = inspect.signature(func)
    except (TypeError, ValueError):
        return True  # builtins without a signature: the smoke run will tell
    try:
        signature.bind(object(), *(object() for _ in _SIGNATURES[method]))
    except TypeError:
        problems.append(f"{method}{signature} does not accept the documented arguments "
                        f"{documented} (the interpreter passes them positionally)")
        return False
    return True


# ---------------------------------------------------------------------------- smoke run


class _Signals(Mapping[str, Any]):
    """A read-only signal table that remembers which names the behavior asked for."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        self._values = dict(values)
        self.asked: set[str] = set()

    def __getitem__(self, name: str) -> Any:
        self.asked.add(name)
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def advance(self, t: float) -> None:
        self._values["t"] = t
        self._values["state.time_s"] = t


@dataclass
class _Context:
    """What the interpreter hands a behavior: this tick's signals, the time, its state."""

    signals: _Signals
    t: float = 0.0
    state: str = SMOKE_STATE


def _signal_values(reads: tuple[str, ...], overrides: Mapping[str, Any]) -> dict[str, Any]:
    values: dict[str, Any] = {name: _NOMINAL_SIGNALS.get(name, _ZERO[spec.type])
                              for name, spec in STANDARD_SIGNALS.items()}
    for name in reads:
        values.setdefault(name, 0.0)
    values.update(overrides)
    return values


Trace = list[tuple[float, object, dict[str, Any], dict[str, Any]]]


@dataclass(frozen=True)
class _Contract:
    """What the declarations allow a smoke run to see a behavior do."""

    outcomes: frozenset[str]
    reads: frozenset[str]
    publishes: Mapping[str, SignalSpec]


def _specs(publishes: Any) -> list[SignalSpec]:
    if not isinstance(publishes, (tuple, list)):
        return []
    return [spec for spec in publishes if isinstance(spec, SignalSpec)]


def _smoke_run(cls: type[Behavior], params: Mapping[str, Any], values: Mapping[str, Any],
               contract: _Contract, problems: list[str]) -> Trace | None:
    """Start, step and stop one fresh instance; the trace, or None when a problem was found."""
    before = len(problems)
    trace: Trace = []
    signals = _Signals(values)
    ctx = _Context(signals)
    try:
        behavior = cls()
    except Exception as exc:
        problems.append(f"{cls.__name__}() failed: {_exc_text(exc)}")
        return None
    shown = dict(params)
    started = False
    try:
        # Typed as returning None, but a plugin may return something anyway: look at it.
        start: Any = behavior.start
        returned = start(ctx, MappingProxyType(copy.deepcopy(dict(params))), 0.0)
        started = True
        if returned is not None:
            problems.append(f"start returned {returned!r}; it must return None (outcomes come "
                            "from step)")
    except Exception as exc:
        problems.append(f"start(ctx, {shown}, 0.0) raised {_exc_text(exc)}")
    ticks = round(SMOKE_DURATION_S / DT_S)
    for tick in range(ticks + 1) if started else ():
        # t from the tick index, not by summing DT_S, so the run is the same bit for bit.
        t = tick * DT_S
        signals.advance(t)
        ctx.t = t
        try:
            result = behavior.step(ctx, t)
        except Exception as exc:
            problems.append(f"step(ctx, {t:g}) raised {_exc_text(exc)}")
            break
        problem = _result_problem(result, contract)
        if problem is not None:
            problems.append(f"step(ctx, {t:g}) {problem}")
            break
        trace.append((t, result.status, _snapshot(result.commands),
                      _snapshot(getattr(result, "signals", None) or {})))
        if result.status is not Status.RUNNING:
            break
    try:
        behavior.stop(StopReason.PREEMPTED)
    except Exception as exc:
        problems.append(f"stop(StopReason.PREEMPTED) raised {_exc_text(exc)}")
    for name in sorted(signals.asked - contract.reads):
        known = "" if name in values else " (it is not a standard signal either)"
        problems.append(f"it read the signal '{name}' without declaring it in reads{known}")
    return trace if len(problems) == before else None


def _result_problem(result: object, contract: _Contract) -> str | None:
    if not isinstance(result, StepResult):
        return (f"returned {result!r} ({type(result).__name__}), not a "
                "missionlang.behavior.StepResult")
    status = result.status
    if status is not Status.RUNNING:
        if status == Status.RUNNING.value:
            return ("returned the string 'running' as status: use Status.RUNNING (a plain "
                    "string is taken as an outcome name)")
        if not isinstance(status, str):
            return f"returned status {status!r}: expected Status.RUNNING or an outcome name"
        if status not in contract.outcomes:
            declared = ", ".join(f"'{o}'" for o in sorted(contract.outcomes))
            return (f"returned the outcome '{status}', which it does not declare "
                    f"(declared: {declared})")
    commands = result.commands
    if not isinstance(commands, Mapping):
        return f"returned commands {commands!r}: expected a mapping of name to value"
    for key, value in commands.items():
        if not isinstance(key, str):
            return f"returned a command named {key!r}: command names are strings"
        problem = _command_problem(value)
        if problem is not None:
            return f"returned command '{key}' = {value!r}: {problem}"
    published = getattr(result, "signals", None) or {}
    if not isinstance(published, Mapping):
        return f"returned signals {published!r}: expected a mapping of signal name to value"
    for key, value in published.items():
        spec = contract.publishes.get(key)
        if spec is None:
            return f"published the signal {key!r}, which it does not declare in publishes"
        problem = _signal_problem(value, spec.type)
        if problem is not None:
            return f"published '{key}' = {value!r}: {problem}"
    return None


def _signal_problem(value: object, kind: SignalType) -> str | None:
    if kind is SignalType.RECORDS:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, Mapping)
                                                           for v in value):
            return "a records signal takes a tuple of mappings"
        return None
    if kind is SignalType.BOOL:
        return None if isinstance(value, bool) else "a bool signal takes True or False"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return f"{kind.value} signal takes a number, not {type(value).__name__}"
    if kind is SignalType.INT and not isinstance(value, numbers.Integral):
        return "an int signal takes a whole number"
    return None if math.isfinite(float(value)) else "NaN and infinity cannot be published"


def _command_problem(value: object) -> str | None:
    if isinstance(value, (bool, str)):
        return None
    if isinstance(value, numbers.Real):
        return None if math.isfinite(float(value)) else "NaN and infinity cannot be commanded"
    if isinstance(value, (list, tuple)):
        for item in value:
            if isinstance(item, bool) or not isinstance(item, numbers.Real):
                return f"a list command holds only numbers, not {type(item).__name__}"
            if not math.isfinite(float(item)):
                return "NaN and infinity cannot be commanded"
        return None
    if isinstance(value, Mapping):  # one level of named fields, e.g. rpyt {roll_rad: ...}
        for key, item in value.items():
            if not isinstance(key, str):
                return f"a mapping command has text keys, not {type(key).__name__}"
            if isinstance(item, (Mapping, list, tuple)):
                return f"field '{key}': a mapping command holds numbers, bools and strings"
            problem = _command_problem(item)
            if problem:
                return f"field '{key}': {problem}"
        return None
    return (f"a command is a finite number, a bool, a string, a list of numbers or a mapping "
            f"of them, not {type(value).__name__}")


def _snapshot(commands: Mapping[str, Any]) -> dict[str, Any]:
    # Copied, so a behavior that reuses and mutates one list or dict cannot rewrite earlier
    # ticks.
    return {k: list(v) if isinstance(v, (list, tuple)) else dict(v) if isinstance(v, Mapping)
            else v for k, v in commands.items()}


def _exc_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"
