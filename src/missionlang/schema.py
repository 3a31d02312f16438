"""The JSON Schema of missions: loading it, checking data against it, composing behaviors into it.

Owns schemas/mission.schema.json (shipped in the wheel, found by missionlang.resources), the
translation of jsonschema errors into diagnostics with line, column and a readable message, and
``compose_with_behaviors`` for editor completion of ``with:`` blocks. Imports the loader's source
map and diagnostics only; must not import the compiler or anything later.
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from typing import Any

from missionlang.diagnostics import Diagnostic, did_you_mean, suggestion_hint
from missionlang.loader import SourceMap
from missionlang.resources import schema_path

SCHEMA_FILE = "mission.schema.json"
SCHEMA_COMMENT_PREFIX = "# yaml-language-server: $schema="


@cache
def load_schema(filename: str) -> dict[str, Any]:
    """One of the schemas shipped in the package (mission, scenario, world), parsed once."""
    text = schema_path(filename).read_text("utf-8")
    return json.loads(text)


def mission_schema() -> dict[str, Any]:
    """The mission schema as shipped (a fresh deep copy is cheap enough where one is needed)."""
    return load_schema(SCHEMA_FILE)


def schema_id() -> str:
    return str(mission_schema()["$id"])


@cache
def _validator() -> Any:
    from jsonschema import Draft202012Validator

    return Draft202012Validator(mission_schema())


@cache
def _def_names() -> dict[int, str]:
    """Identity of each $defs subschema → its name, to tell which definition an error is in."""
    return {id(sub): name for name, sub in mission_schema()["$defs"].items()}


def _type_name(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, str):
        return f"the text '{value}'" if len(value) < 40 else "text"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


_TYPE_WORDS = {
    "object": "a mapping",
    "array": "a list",
    "string": "text",
    "number": "a number",
    "integer": "a whole number",
    "boolean": "true or false",
    "null": "null",
}

_DEF_EXPECT = {
    "identifier": "a name (letters, digits, underscores; not starting with a digit)",
    "param_name": "a param name (letters, digits, underscores; starting with a letter)",
    "state_ref": "a state name (or a dotted path outer.inner)",
    "quantity": "a number or a quantity with a unit, such as '500 ms' or '5 cm'",
    "duration": "a non-negative duration, such as 20 (seconds), '500 ms' or '$timeout'",
    "frequency": "a positive frequency, such as 50 (Hz) or '50 Hz'",
    "count": "a whole number of at least 1 (or a $param)",
    "action": "an action: a name or a one-key mapping such as 'log: text'",
    "param_ref": "a parameter reference such as '$grip_timeout'",
}

_TRIGGERS = ("event", "outcome", "when", "after")

# Keys users write from other state-machine tools, and the missionlang key they mean.
SYNONYMS = {
    "target": "to", "goto": "to", "next": "to", "dest": "to", "destination": "to",
    "trigger": "event", "on_event": "event", "timeout": "after", "guard": "when",
    "condition": "when", "cond": "when", "params": "with", "args": "with", "action": "do",
    "actions": "do", "on_enter": "enter", "entry": "enter", "on_exit": "exit",
    "children": "states", "substates": "states", "include": "use", "import": "use",
    "terminal": "final", "start": "initial", "retries": "retry",
}


# jsonschema interprets the schema at a cost per value; fastjsonschema turns it into Python code
# once (about 40 ms) and then checks ~8x faster. Large documents take the fast check first and
# only fall back to jsonschema, for its detailed errors, when something is wrong.
FAST_CHECK_MIN_VALUES = 3000


def _draft7(schema: Any) -> Any:
    """The schema as fastjsonschema reads it: it implements draft-07, where the 2020-12
    keywords ``dependentSchemas`` / ``dependentRequired`` are both spelt ``dependencies``.
    (tests/test_property.py holds the two checks' verdicts equal.)"""
    if isinstance(schema, list):
        return [_draft7(s) for s in schema]
    if not isinstance(schema, dict):
        return schema
    out = {k: _draft7(v) for k, v in schema.items()
           if k not in ("dependentSchemas", "dependentRequired", "$schema")}
    deps = {**schema.get("dependentRequired", {}),
            **{k: _draft7(v) for k, v in schema.get("dependentSchemas", {}).items()}}
    if deps:
        out["dependencies"] = deps
    if "$schema" in schema:
        out["$schema"] = "http://json-schema.org/draft-07/schema#"
    return out


@cache
def _fast_check() -> Any:
    import fastjsonschema

    return fastjsonschema.compile(_draft7(mission_schema()))


def is_valid_fast(data: object) -> bool:
    """The fast check's verdict (tests hold it equal to jsonschema's)."""
    import fastjsonschema

    try:
        _fast_check()(data)
    except fastjsonschema.JsonSchemaException:
        return False
    return True


class ValueChecker:
    """Checks values against one small schema (a behavior param, an action argument).

    The fast check answers the common case (the value is fine) without importing jsonschema;
    only a failing value pays for jsonschema's detailed errors.
    """

    def __init__(self, schema: Mapping[str, Any]):
        self.schema = dict(schema)
        self._fast: Any = None
        self._full: Any = None

    def errors(self, value: object) -> list[Any]:
        import fastjsonschema

        if self._fast is None:
            self._fast = fastjsonschema.compile(_draft7(self.schema))
        try:
            self._fast(value)
            return []
        except fastjsonschema.JsonSchemaException:
            pass
        if self._full is None:
            from jsonschema import Draft202012Validator

            self._full = Draft202012Validator(self.schema)
        return list(self._full.iter_errors(value))


def validate_data(data: object, source: SourceMap) -> list[Diagnostic]:
    """Every schema problem of ``data``, as diagnostics in document order."""
    if len(source.values) >= FAST_CHECK_MIN_VALUES and is_valid_fast(data):
        return []
    problems: list[Diagnostic] = []
    seen: set[tuple[tuple[Any, ...], str]] = set()
    for error in _validator().iter_errors(data):
        for d in _translate(error, source):
            key = (d.path, d.message)
            if key not in seen:
                seen.add(key)
                problems.append(d)
    problems = _drop_knock_on(problems)
    problems.sort(key=lambda d: (d.line, d.column, d.message))
    return problems


def validate_against(schema: Mapping[str, Any], data: object, source: SourceMap
                     ) -> list[Diagnostic]:
    """Every problem of ``data`` against another of missionlang's schemas (scenarios, worlds),
    with the same readable translation as missions."""
    from jsonschema import Draft202012Validator

    problems: list[Diagnostic] = []
    seen: set[tuple[tuple[Any, ...], str]] = set()
    for error in Draft202012Validator(dict(schema)).iter_errors(data):
        path = tuple(error.absolute_path)
        if error.validator == "oneOf" and len(path) == 2 and path[0] == "timeline":
            found = [source.diagnostic(path, "ML204", "a timeline step has either 'event' or "
                                       "'set' (not both, not neither)",
                                       hint="e.g. '- {at: 12 s, event: pick}' or "
                                       "'- {at: 12 s, set: {battery.percent: 20}}'")]
        elif error.validator == "oneOf" and len(path) == 2 and path[0] == "expect":
            found = [source.diagnostic(path, "ML204", "an expectation checks exactly one of "
                                       "state, final, final_state or signal (with min or max)",
                                       hint="e.g. '- {state: hovering, within: [1 s, 3 s]}' "
                                       "or '- {final: success}'")]
        else:
            found = list(_translate(error, source))
        for d in found:
            if (d.path, d.message) not in seen:
                seen.add((d.path, d.message))
                problems.append(d)
    problems = _drop_knock_on(problems, sorted(_schema_keys(schema)))
    problems.sort(key=lambda d: (d.line, d.column, d.message))
    return problems


def _drop_knock_on(problems: list[Diagnostic], keys: Sequence[str] | None = None
                   ) -> list[Diagnostic]:
    """A misspelt key (``stats:`` for ``states:``) also makes the real key "missing"; report
    the misspelling only."""
    misspelt: dict[tuple[Any, ...], set[str]] = {}
    for d in problems:
        if d.code == "ML201" and d.path:
            close = set(did_you_mean(str(d.path[-1]), keys or _ALL_KEYS))
            if str(d.path[-1]) in SYNONYMS:
                close.add(SYNONYMS[str(d.path[-1])])
            misspelt.setdefault(d.path[:-1], set()).update(close)
    out = []
    for d in problems:
        if d.code == "ML202" and d.message.split("'")[1] in misspelt.get(d.path, set()):
            continue
        if d.code == "ML205" and "'with' but no" in d.message and \
                misspelt.get(d.path[:-1], set()) & {"behavior", "use"}:
            continue
        out.append(d)
    return out


def _schema_keys(schema: Mapping[str, Any] | None = None) -> set[str]:
    keys: set[str] = set()
    stack: list[Any] = [schema if schema is not None else mission_schema()]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            keys.update(node.get("properties", {}))
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    return keys


_ALL_KEYS = sorted(_schema_keys())


def _translate(error: Any, source: SourceMap) -> Iterable[Diagnostic]:
    path = tuple(error.absolute_path)
    validator = error.validator
    instance = error.instance
    schema = error.schema
    def_name = _def_names().get(id(schema))
    schema_path = tuple(error.absolute_schema_path)

    if validator == "additionalProperties" and isinstance(instance, dict):
        allowed = list(schema.get("properties", {}))
        extra = [k for k in instance if k not in schema.get("properties", {})]
        where = _where(path)
        for key in extra:
            hint: str | None = suggestion_hint(key, allowed, "keys")
            if SYNONYMS.get(key) in allowed:
                hint = f"missionlang writes this as '{SYNONYMS[key]}'. " + str(hint)
            yield source.diagnostic((*path, key), "ML201", f"unknown key '{key}'{where}",
                                    hint=hint, key=True)
        return
    if "dependentSchemas" in schema_path or (
        validator == "anyOf" and def_name in ("transition", "interrupt")
    ):
        kind = "interrupt" if path and len(path) >= 2 and path[-2] == "interrupts" else \
            "transition"
        yield _trigger_problem(kind, instance, path, source)
        return
    if path and _is_state_path(path) and isinstance(instance, dict) and "allOf" in schema_path \
            and validator in ("not", "required", "anyOf"):
        # The state's shape rules (one of behavior / states / use, composite needs initial...).
        yield _state_shape_problem(error, instance, path, source)
        return
    if validator == "required":
        missing = [k for k in error.validator_value if k not in instance]
        for key in missing:
            yield source.diagnostic(path, "ML202", f"missing required key '{key}'{_where(path)}",
                                    hint=_required_hint(key, path), key=bool(path))
        return
    if "propertyNames" in schema_path and isinstance(instance, str):
        fixed = re.sub(r"[^A-Za-z0-9_]", "_", instance)
        if path == ("params",):
            fixed = fixed.lstrip("_0123456789") or "p"
        elif fixed[:1].isdigit():
            fixed = "_" + fixed
        yield source.diagnostic(
            (*path, instance), "ML203", f"'{instance}' is not a valid name{_where(path)}",
            hint=("param names use letters, digits and underscores and start with a letter"
                  if path == ("params",) else "names use letters, digits and underscores and "
                  "do not start with a digit") + f": write '{fixed}'", key=True,
        )
        return
    if def_name == "action" and isinstance(instance, dict) and len(instance) > 1:
        yield source.diagnostic(path, "ML203", "an action is a mapping with exactly one key "
                                f"(the action's name), got {len(instance)} keys",
                                hint="split it into several list items, one action each")
        return
    if validator in ("anyOf", "oneOf", "pattern") and def_name in _DEF_EXPECT:
        yield source.diagnostic(
            path, "ML203", f"expected {_DEF_EXPECT[def_name]}, got {_type_name(instance)}",
        )
        return
    if validator == "type":
        expected = error.validator_value
        words = (
            " or ".join(str(_TYPE_WORDS.get(t, t)) for t in expected)
            if isinstance(expected, list) else _TYPE_WORDS.get(expected, expected)
        )
        yield source.diagnostic(path, "ML203", f"expected {words}, got {_type_name(instance)}",
                                hint=_type_hint(path, expected))
        return
    if validator == "const":
        yield source.diagnostic(
            path, "ML203", f"expected {json.dumps(error.validator_value)}, got "
            f"{_type_name(instance)}",
            hint="this file is missionlang version 1: write 'missionlang: 1'"
            if path == ("missionlang",) else None,
        )
        return
    if validator == "enum":
        choices = " or ".join(json.dumps(c) for c in error.validator_value)
        hint = None
        if path and path[-1] == "final":
            hint = "a final state ends in success or failure: write 'final: success' or " \
                "'final: failure'"
        yield source.diagnostic(path, "ML203", f"expected {choices}, got "
                                f"{_type_name(instance)}", hint=hint)
        return
    if validator in ("minProperties", "minItems", "minLength"):
        name = f"'{path[-1]}'" if path and isinstance(path[-1], str) else "this value"
        empty_hint = "add at least one state" if path and path[-1] == "states" else None
        yield source.diagnostic(path, "ML203", f"{name} must not be empty", hint=empty_hint)
        return
    yield source.diagnostic(path, "ML200", error.message)


def _type_hint(path: tuple[Any, ...], expected: object) -> str | None:
    if not path and expected == "object":
        return "a mission file is a mapping of keys such as missionlang, name, initial and " \
            "states; remove the leading '- '"
    if path == ("events",):
        return "write events as a mapping of name: description"
    if path and path[-1] == "states":
        return "write states as a mapping of name: state"
    return None


def _is_identifier(key: object) -> bool:
    return isinstance(key, str) and key.isidentifier() and key.isascii()


def _is_state_path(path: tuple[Any, ...]) -> bool:
    return len(path) >= 2 and path[-2] == "states"


def _where(path: tuple[Any, ...]) -> str:
    if not path:
        return " at the top level"
    if len(path) >= 2 and path[-2] == "states":
        return f" in state '{path[-1]}'"
    if len(path) >= 2 and path[-2] == "transitions":
        return " in a transition"
    if len(path) >= 2 and path[-2] == "interrupts":
        return " in an interrupt"
    return f" in '{path[-1]}'" if isinstance(path[-1], str) else ""


def _required_hint(key: str, path: tuple[Any, ...] = ()) -> str | None:
    if key == "states" and path:
        return None
    return {
        "initial": "name the state the mission (or composite state) starts in",
        "states": "a mission needs a 'states' mapping",
        "missionlang": "start the file with 'missionlang: 1'",
        "name": "give the mission a name",
        "to": "every transition names its target with 'to:'",
        "then": "'retry' needs 'then:', the state to go to when the retries are used up",
        "max": "'retry' needs 'max:', the number of retries",
        "default": "the long form of a param is {default: ..., unit: ..., description: ...}",
    }.get(key)


def _trigger_problem(kind: str, instance: object, path: tuple[Any, ...],
                     source: SourceMap) -> Diagnostic:
    allowed = ("when", "event") if kind == "interrupt" else _TRIGGERS
    present = [k for k in instance if k in allowed] if isinstance(instance, dict) else []
    noun = "an interrupt" if kind == "interrupt" else "a transition"
    options = ", ".join(allowed)
    if not present:
        example = ("e.g. 'when: battery.percent < 25' or 'event: land'" if kind == "interrupt"
                   else "e.g. 'outcome: reached', 'event: pick', 'after: 20 s' or "
                   "'when: battery.percent < 25'")
        return source.diagnostic(path, "ML204", f"{noun} needs a trigger: one of {options}",
                                 hint=example)
    if "after" in present and "when" in present and len(present) == 2:
        return source.diagnostic(
            (*path, "when"), "ML204", "'when' cannot be combined with 'after'", key=True,
            hint="'when' is an extra condition on 'event' or 'outcome' only; for a guard "
            "that must hold for a while write 'when: EXPR for DURATION'",
        )
    second = next((k for k in present[1:] if k != "when"), present[1])
    return source.diagnostic(
        (*path, second), "ML204",
        f"{noun} has more than one trigger ({' and '.join(present)})", key=True,
        hint="an interrupt fires on 'when' or on 'event', not both; split it into two "
        "interrupts" if kind == "interrupt" else "use exactly one of event, outcome, when, "
        "after (when may also guard an event or an outcome); split it into two transitions",
    )


def _state_shape_problem(error: Any, instance: object, path: tuple[Any, ...],
                         source: SourceMap) -> Diagnostic:
    keys = set(instance) if isinstance(instance, dict) else set()
    name = path[-1] if path else "?"
    if "final" in keys and keys & {"transitions", "states", "use", "behavior"}:
        bad = next(k for k in ("transitions", "states", "use", "behavior") if k in keys)
        return source.diagnostic((*path, bad), "ML205",
                                 f"final state '{name}' cannot have '{bad}'", key=True,
                                 hint="a final state ends the mission or its composite and runs "
                                 f"nothing; remove 'final' or '{bad}'")
    if "states" in keys and "initial" not in keys:
        return source.diagnostic((*path, "states"), "ML206",
                                 f"composite state '{name}' has no 'initial' state", key=True,
                                 hint="add 'initial:' naming one of its child states")
    if "initial" in keys and "states" not in keys:
        return source.diagnostic((*path, "initial"), "ML206",
                                 f"state '{name}' has 'initial' but no child 'states'", key=True)
    for a, b in (("behavior", "states"), ("behavior", "use"), ("states", "use"),
                 ("initial", "use")):
        if a in keys and b in keys:
            return source.diagnostic((*path, b), "ML205",
                                     f"state '{name}' cannot have both '{a}' and '{b}'", key=True,
                                     hint="a state runs one behavior, or holds child states, "
                                     "or binds a sub-mission with 'use'")
    if "with" in keys and not keys & {"behavior", "use"}:
        return source.diagnostic((*path, "with"), "ML205",
                                 f"state '{name}' has 'with' but no 'behavior' or 'use'",
                                 key=True)
    if "history" in keys and not keys & {"states", "use"}:
        return source.diagnostic((*path, "history"), "ML205",
                                 f"state '{name}' has 'history' but no child states", key=True,
                                 hint="history: belongs on a composite state (states: or use:), "
                                 "which remembers where it was left")
    return source.diagnostic(path, "ML200", error.message)


def compose_with_behaviors(behaviors: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The mission schema with each behavior's params schema applied to ``with:``.

    ``behaviors`` maps a behavior name to the JSON Schema of its params. The result lists the
    names for completion and adds, per behavior, ``if behavior == name then with: <schema>`` so an
    editor checks each ``with:`` block against the behavior the state names.
    """
    schema = copy.deepcopy(mission_schema())
    state = schema["$defs"]["state"]
    names = sorted(behaviors)
    if names:
        state["properties"]["behavior"] = {
            "description": state["properties"]["behavior"]["description"],
            "enum": names,
        }
    schema["$defs"]["behavior_params"] = {}
    for name in names:
        params = copy.deepcopy(dict(behaviors[name]))
        params.pop("$schema", None)
        params.pop("$id", None)
        schema["$defs"]["behavior_params"][name] = params
        state["allOf"].append({
            "if": {"required": ["behavior"], "properties": {"behavior": {"const": name}}},
            "then": {"properties": {"with": {"$ref": f"#/$defs/behavior_params/{name}"}}},
        })
    schema["title"] = schema["title"] + " (with behaviors: " + (", ".join(names) or "none") + ")"
    return schema
