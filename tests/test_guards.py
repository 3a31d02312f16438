"""Tests for missionlang.guards: lexing, parsing, checking, compiling and evaluating guards."""

from __future__ import annotations

import builtins
import dataclasses
import math
import pickle
from collections.abc import Callable, Iterator, Mapping
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from missionlang.guards import (
    FUNCTIONS,
    KEYWORDS,
    BinOp,
    Boolean,
    Call,
    CheckedGuard,
    Compare,
    Expr,
    Guard,
    GuardEnv,
    GuardError,
    GuardRuntimeError,
    InState,
    Logic,
    Name,
    Neg,
    Not,
    Number,
    Param,
    SignalMissing,
    check_guard,
    parse_guard,
)
from missionlang.signals import RESERVED_WORDS, STANDARD_SIGNALS, SignalSpec, SignalType
from missionlang.units import (
    ANGLE,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    PERCENT,
    TIME,
    VELOCITY,
    Quantity,
)

S = STANDARD_SIGNALS
STATES = {"Hover": "mission.Hover", "Grasp": "mission.Approach.Grasp", "Land": "mission.Land"}
PARAMS: dict[str, Quantity | bool | float] = {
    "height": Quantity(1.5, LENGTH),
    "hold": Quantity(0.5, TIME),
    "max_force": Quantity(8.0, FORCE),
    "low_battery": Quantity(25.0, PERCENT),
    "gain": 2.0,
    "scale": Quantity(3.0, DIMENSIONLESS),
    "strict": True,
}


def resolve(name: str) -> str | None:
    return STATES.get(name)


def check(text: str, **overrides: Any) -> tuple[CheckedGuard | None, list[GuardError]]:
    options: dict[str, Any] = {"signals": S, "params": PARAMS, "resolve_state": resolve}
    options.update(overrides)
    return check_guard(parse_guard(text), **options)


def compiled(text: str, **overrides: Any) -> CheckedGuard:
    result, errors = check(text, **overrides)
    assert errors == [], [str(error) for error in errors]
    assert result is not None
    return result


def parse_error(text: str) -> GuardError:
    with pytest.raises(GuardError) as caught:
        parse_guard(text)
    return caught.value


def check_errors(text: str, **overrides: Any) -> list[GuardError]:
    result, errors = check(text, **overrides)
    assert result is None
    assert errors
    return errors


def evaluate(text: str, signals: Mapping[str, float | int | bool],
             states: frozenset[str] = frozenset()) -> bool:
    return compiled(text).evaluate(GuardEnv(signals, states))


def show(node: Expr) -> str:
    """Fully parenthesised rendering of an AST, to assert precedence and associativity."""
    match node:
        case Number():
            return node.text.replace(" ", "")
        case Boolean():
            return "true" if node.value else "false"
        case Param():
            return f"${node.name}"
        case Name():
            return node.name
        case Neg():
            return f"(-{show(node.operand)})"
        case Not():
            return f"(not {show(node.operand)})"
        case BinOp() | Compare() | Logic():
            return f"({show(node.left)} {node.op} {show(node.right)})"
        case Call():
            return f"{node.func}({', '.join(show(arg) for arg in node.args)})"
        case InState():
            return f"in_state({node.state})"
    raise AssertionError(node)


# --- parsing: structure, precedence, offsets -------------------------------------------------


@pytest.mark.parametrize(
    ("text", "tree"),
    [
        ("a or b and c", "(a or (b and c))"),
        ("a and b or c", "((a and b) or c)"),
        ("a or b or c", "((a or b) or c)"),
        ("a and b and c", "((a and b) and c)"),
        ("not a and b", "((not a) and b)"),
        ("not a or not b", "((not a) or (not b))"),
        ("not not a", "(not (not a))"),
        ("not x < 1", "(not (x < 1))"),
        ("x < 1 or y > 2 and z == 3", "((x < 1) or ((y > 2) and (z == 3)))"),
        ("1 + 2 * 3", "(1 + (2 * 3))"),
        ("1 * 2 + 3", "((1 * 2) + 3)"),
        ("1 - 2 - 3", "((1 - 2) - 3)"),
        ("8 / 4 / 2", "((8 / 4) / 2)"),
        ("8 / 4 * 2", "((8 / 4) * 2)"),
        ("(1 + 2) * 3", "((1 + 2) * 3)"),
        ("-x * y", "((-x) * y)"),
        ("- - x", "(-(-x))"),
        ("a - -b", "(a - (-b))"),
        ("-(a + b)", "(-(a + b))"),
        ("a + b < c * d", "((a + b) < (c * d))"),
        ("(a or b) and c", "((a or b) and c)"),
        ("x <= 1", "(x <= 1)"),
        ("x >= 1", "(x >= 1)"),
        ("x == 1", "(x == 1)"),
        ("x != 1", "(x != 1)"),
        ("x > 1", "(x > 1)"),
        ("true and false", "(true and false)"),
        ("$h > pose.z", "($h > pose.z)"),
        ("abs(x) < max(a, b, c)", "(abs(x) < max(a, b, c))"),
        ("min(a + 1, -b) > norm(x)", "(min((a + 1), (-b)) > norm(x))"),
        ("in_state(Hover) or in_state('Land')", "(in_state(Hover) or in_state(Land))"),
        ("in_state(Approach.Grasp)", "in_state(Approach.Grasp)"),
        ('in_state("Hover")', "in_state(Hover)"),
        ("2 m*3 > x", "((2m * 3) > x)"),
        ("4 m/2 > x", "((4m / 2) > x)"),
        ("4 m / s > x", "((4m / s) > x)"),
        ("t > 5 and x", "((t > 5) and x)"),
        ("t > 5 or x", "((t > 5) or x)"),
        ("5 min > t", "(5min > t)"),
        ("x\n  and\ty", "(x and y)"),
    ],
)
def test_precedence_and_structure(text: str, tree: str) -> None:
    assert show(parse_guard(text).expr) == tree


@pytest.mark.parametrize("op", ["<", "<=", ">", ">=", "==", "!="])
def test_every_comparison_operator(op: str) -> None:
    node = parse_guard(f"pose.z {op} 1 m").expr
    assert isinstance(node, Compare)
    assert node.op == op
    assert node.op_offset == 7


def test_offsets_and_lengths() -> None:
    guard = parse_guard("pose.z > 1.5 m and not gripper.engaged for 500 ms")
    assert guard.text == "pose.z > 1.5 m and not gripper.engaged for 500 ms"
    root = guard.expr
    assert isinstance(root, Logic)
    assert (root.op, root.offset, root.length, root.op_offset) == ("and", 0, 38, 15)
    compare = root.left
    assert isinstance(compare, Compare)
    assert (compare.offset, compare.length) == (0, 14)
    assert compare.left == Name("pose.z", 0, 6)
    assert compare.right == Number(1.5, LENGTH, True, "1.5 m", 9, 5)
    negation = root.right
    assert isinstance(negation, Not)
    assert (negation.offset, negation.length) == (19, 19)
    assert negation.operand == Name("gripper.engaged", 23, 15)
    assert guard.hold == Number(0.5, TIME, True, "500 ms", 43, 6)


def test_node_offsets_of_calls_params_and_states() -> None:
    expr = parse_guard("max($gain, abs(-t)) > 1 or in_state( 'Hover' )").expr
    assert isinstance(expr, Logic)
    call = expr.left.left  # type: ignore[union-attr]
    assert isinstance(call, Call)
    assert (call.func, call.offset, call.length) == ("max", 0, 19)
    assert call.args[0] == Param("gain", 4, 5)
    inner = call.args[1]
    assert isinstance(inner, Call) and (inner.offset, inner.length) == (11, 7)
    negation = inner.args[0]
    assert isinstance(negation, Neg) and (negation.offset, negation.length) == (15, 2)
    assert expr.right == InState("Hover", 37, 7)


def test_nodes_are_frozen() -> None:
    node = parse_guard("x > 1").expr
    with pytest.raises(dataclasses.FrozenInstanceError):
        node.offset = 3  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        parse_guard("x").text = "y"  # type: ignore[misc]


@pytest.mark.parametrize(
    ("text", "value", "has_unit", "dim"),
    [
        ("500ms", 0.5, True, TIME),
        ("500 ms", 0.5, True, TIME),
        ("90 deg", math.pi / 2, True, ANGLE),
        ("5 cm", 0.05, True, LENGTH),
        ("0.3 m/s", 0.3, True, VELOCITY),
        ("9.81 m/s^2", 9.81, True, LENGTH / TIME**2),
        ("9.81 m/s²", 9.81, True, LENGTH / TIME**2),
        ("2 N", 2.0, True, FORCE),
        ("2 N*m", 2.0, True, FORCE * LENGTH),
        ("150 g", 0.15, True, Quantity.of(1, "kg").dim),
        ("25 %", 25.0, True, PERCENT),
        ("25%", 25.0, True, PERCENT),
        ("1e3 mm", 1.0, True, LENGTH),
        ("2.5e-1", 0.25, False, DIMENSIONLESS),
        (".5", 0.5, False, DIMENSIONLESS),
        ("7.", 7.0, False, DIMENSIONLESS),
        ("3", 3.0, False, DIMENSIONLESS),
        ("50 Hz", 50.0, True, TIME**-1),
        ("2 min", 120.0, True, TIME),
        ("10 us", 1e-5, True, TIME),
    ],
)
def test_number_literals(text: str, value: float, has_unit: bool, dim: Any) -> None:
    node = parse_guard(text).expr
    assert isinstance(node, Number)
    assert node.value == value
    assert node.has_unit is has_unit
    assert node.dim == dim
    assert (node.offset, node.length) == (0, len(text))


def test_true_false_and_params() -> None:
    assert parse_guard("true").expr == Boolean(True, 0, 4)
    assert parse_guard("false").expr == Boolean(False, 0, 5)
    assert parse_guard("$height").expr == Param("height", 0, 7)


def test_keywords_and_functions() -> None:
    assert {"and", "or", "not", "for", "true", "false"} == KEYWORDS
    assert RESERVED_WORDS == KEYWORDS
    assert set(FUNCTIONS) == {"abs", "min", "max", "norm", "in_state"}


def test_for_clause() -> None:
    guard = parse_guard("t > 1 s for $hold")
    assert guard.hold == Param("hold", 12, 5)
    assert parse_guard("t > 1 s").hold is None
    assert show(parse_guard("t > 1 for 2 s + 1 s").hold) == "(2s + 1s)"  # type: ignore[arg-type]


def test_guard_is_a_frozen_dataclass() -> None:
    assert parse_guard("x") == Guard(Name("x", 0, 1), None, "x")


# --- parse errors ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "code", "offset", "message"),
    [
        ("pose.z > 1 m and", "ML400", 16,
         "expected an expression after 'and', found end of guard"),
        ("pose.z > 1 m or", "ML400", 15, "expected an expression after 'or', found end of guard"),
        ("pose.z >", "ML400", 8, "expected an expression after '>', found end of guard"),
        ("", "ML400", 0, "expected an expression, found end of guard"),
        ("   ", "ML400", 3, "expected an expression, found end of guard"),
        ("and x", "ML400", 0, "expected an expression, found 'and'"),
        ("pose.z > 1 m y", "ML400", 13,
         "expected an operator, 'for' or end of guard, found 'y'"),
        ("pose.z > 1 m 2", "ML400", 13,
         "expected an operator, 'for' or end of guard, found '2'"),
        ("pose.z > 1 m)", "ML400", 12,
         "expected an operator, 'for' or end of guard, found ')'"),
        ("(pose.z > 1 m", "ML400", 0,
         "this '(' is not closed (found end of guard where ')' was expected)"),
        ("x * (y + ", "ML400", 9, "expected an expression after '+', found end of guard"),
        ("x > )", "ML400", 4, "expected an expression after '>', found ')'"),
        ("a<b<c", "ML400", 3, None),
        ("a < b < c", "ML400", 6, None),
        ("a == b != c", "ML400", 7, None),
        ("not a < b >= c", "ML400", 10, None),
        ("x = 1", "ML400", 2, None),
        ("x && y", "ML400", 2, None),
        ("x || y", "ML400", 2, None),
        ("x ! y", "ML400", 2, None),
        ("2 ** 3 > x", "ML400", 2, None),
        ("x ^ 2 > 1", "ML400", 2, None),
        ("x > % ", "ML400", 4, None),
        ("t @ 1", "ML400", 2, "unexpected character '@'"),
        ("t > 1 é", "ML400", 6, None),
        ("'abc' == t", "ML400", 0, "strings are only allowed as the argument of in_state()"),
        ("max('a', 1)", "ML400", 4, None),
        ("in_state('Hover", "ML400", 9, "unterminated string"),
        ("pose. z > 1", "ML400", 5, None),
        ("pose.", "ML400", 5, "expected a name after '.', found end of guard"),
        ("$ x > 1", "ML400", 0, None),
        ("$for > 1", "ML400", 0, "'for' is a keyword, not a parameter name"),
        ("x < not y", "ML400", 4, None),
        ("-not x", "ML400", 1, None),
        ("t > 1 s for 1 s for 2 s", "ML400", 16, None),
        ("t > 1 s for 2 s and x", "ML400", 16, None),
        ("(t > 1 s for 2 s)", "ML400", 0, None),
        ("for 2 s", "ML400", 0, None),
        ("abs() > 1", "ML400", 0, "abs() takes exactly 1 argument, got 0"),
        ("abs(x, y) > 1", "ML400", 0, "abs() takes exactly 1 argument, got 2"),
        ("min(t) > 1", "ML400", 0, "min() takes at least 2 arguments, got 1"),
        ("max(t) > 1", "ML400", 0, None),
        ("norm() > 1", "ML400", 0, None),
        ("min(t, ) > 1", "ML400", 7, None),
        ("min(t y) > 1", "ML400", 6, None),
        ("in_state()", "ML400", 9, None),
        ("in_state(1)", "ML400", 9, None),
        ("in_state(Hover, Land)", "ML400", 14, "in_state() takes exactly one state name"),
        ("in_state(Hover", "ML400", 14, None),
        ("in_state('')", "ML400", 9, None),
        ("1e999 > t", "ML400", 0, "number '1e999' is too large"),
        ("__import__('os')", "ML403", 0, "names beginning with an underscore are not allowed"),
        ("x.__class__", "ML403", 2, "names beginning with an underscore are not allowed"),
        ("pose.z.__class__.__bases__", "ML403", 7, None),
        ("_x > 1", "ML403", 0, None),
        ("pose._z > 1", "ML403", 5, None),
        ("a__b > 1", "ML403", 0, None),
        ("$_secret > 1", "ML403", 1, None),
        ("in_state(_State)", "ML403", 9, None),
        ("t > 5 __s", "ML403", 6, None),
        ("open(1)", "ML403", 0, "function 'open' is not allowed"),
        ("t > 1 and eval('1')", "ML403", 10, "function 'eval' is not allowed"),
        ("math.sqrt(2) > 1", "ML403", 0, "function 'math.sqrt' is not allowed"),
        ("print (t)", "ML403", 0, None),
        ("5 parsecs > t", "ML405", 2, "unknown unit 'parsecs'"),
        ("t > 5 parsecs", "ML405", 6, "unknown unit 'parsecs'"),
        ("v > 1 m/parsecs", "ML405", 8, "unknown unit 'parsecs'"),
        ("2 pose.x > 1", "ML405", 2, "unknown unit 'pose'"),
        ("t > 5 secs", "ML405", 6, None),
        ("t > 5 m^", "ML405", 6, None),
    ],
)
def test_parse_errors(text: str, code: str, offset: int, message: str | None) -> None:
    error = parse_error(text)
    assert (error.code, error.offset) == (code, offset), str(error)
    if message is not None:
        assert error.message == message
    assert 0 <= error.offset <= len(text)


def test_forbidden_function_hint_lists_allowed_functions() -> None:
    error = parse_error("open(1)")
    assert error.hint is not None
    for name in FUNCTIONS:
        assert name in error.hint


def test_chained_comparison_hint() -> None:
    error = parse_error("a < b < c")
    assert error.hint == "write 'a < b and b < c'"
    assert error.length == 1


def test_unknown_unit_hints() -> None:
    assert "known units" in (parse_error("5 parsecs > t").hint or "")
    assert "'Hz'" in (parse_error("f > 5 hz").hint or "")
    assert "'*'" in (parse_error("2 pose.x > 1").hint or "")


def test_unknown_unit_length_covers_the_unit() -> None:
    error = parse_error("t > 5 parsecs and x")
    assert (error.offset, error.length) == (6, 7)


def test_error_at_end_has_zero_length() -> None:
    error = parse_error("x >")
    assert (error.offset, error.length) == (3, 0)


def test_deep_nesting_is_a_guard_error() -> None:
    assert parse_error("(" * 500 + "1" + ")" * 500).code == "ML400"
    assert parse_error("-" * 500 + "1").code == "ML400"
    assert parse_error("not " * 500 + "true").code == "ML400"
    assert parse_error(" + ".join(["t"] * 500) + " > 1").code == "ML400"
    assert parse_error("abs(" * 300 + "1" + ")" * 300).code == "ML400"


def test_moderate_nesting_is_fine() -> None:
    text = "(" * 20 + "t" + ")" * 20 + " > 1 and " + " + ".join(["t"] * 40) + " > 1"
    assert evaluate(text, {"t": 2.0}) is True


def test_parse_guard_rejects_non_text() -> None:
    with pytest.raises(GuardError):
        parse_guard(None)  # type: ignore[arg-type]


# --- checking --------------------------------------------------------------------------------


def test_checked_guard_fields() -> None:
    result = compiled("pose.z > $height and in_state(Grasp) and not gripper.engaged for $hold")
    assert result.text == "pose.z > $height and in_state(Grasp) and not gripper.engaged for $hold"
    assert result.hold_s == 0.5
    assert result.signals_used == frozenset({"pose.z", "gripper.engaged"})
    assert result.states_used == frozenset({"mission.Approach.Grasp"})
    assert callable(result.evaluate)


def test_check_guard_accepts_text_and_reports_parse_errors() -> None:
    result, errors = check_guard("t > 1 s", signals=S)
    assert result is not None and errors == []
    result, errors = check_guard("t >", signals=S)
    assert result is None
    assert [(error.code, error.offset) for error in errors] == [("ML400", 3)]


@pytest.mark.parametrize(
    "text",
    [
        "pose.z > 1",
        "1 < pose.z",
        "battery.percent < 25",
        "battery.percent < 25 %",
        "pose.z + 1 > 2 m",
        "1 + pose.z > 2 m",
        "pose.z - 0.5 < 2",
        "min(pose.z, 3) > 1 m",
        "max(1, 2) < pose.z",
        "norm(velocity.x, 1) < 2 m/s",
        "norm(velocity.x, velocity.y, velocity.z) < 0.5 m/s",
        "abs(pose.yaw) < 90 deg",
        "abs(pose.yaw - 1) < 0.1",
        "2 * pose.z > 1 m",
        "pose.z * 2 > 1 m",
        "pose.z / 2 > 1 m",
        "pose.z / t > 0.5 m/s",
        "pose.z / 2 s > 0.1 m/s",
        "pose.z * pose.z > 1 m^2",
        "estimator.contact_force > 2 N",
        "estimator.contact_force * 1 m > 2 N*m",
        "camera.markers_visible >= 1",
        "estimator.thrust_gain > 0.8",
        "pose.z > $height",
        "pose.z > $gain",
        "pose.z > $scale",
        "pose.z > $gain * 1 m",
        "estimator.contact_force < $max_force",
        "battery.percent < $low_battery",
        "$strict",
        "autopilot.armed == true",
        "autopilot.armed != arm.powered",
        "not autopilot.sdk_mode",
        "true",
        "1 < 2",
        "-pose.z < -1 m",
        "t > 2 min",
        "state.time_s > 500ms",
        "speed < 0.3 m/s and tracking.error < 5 cm",
        "pose.yaw > 1 rad or pose.yaw < -1 rad",
        "arm.joint1 - arm.joint2 < 10 deg",
    ],
)
def test_well_typed_guards(text: str) -> None:
    compiled(text)


@pytest.mark.parametrize(
    ("text", "code", "offset", "message"),
    [
        ("batery.percent < 25 %", "ML401", 0, "unknown signal 'batery.percent'"),
        ("t > 1 and pose.w > 1 m", "ML401", 10, "unknown signal 'pose.w'"),
        ("estimator.contact_force > 2 m", "ML402", 24,
         "cannot compare a force (N) with a length (m)"),
        ("pose.z < 2 N", "ML402", 7, "cannot compare a length (m) with a force (N)"),
        ("pose.z + t > 1", "ML402", 7, "cannot add a length (m) and a duration (s)"),
        ("pose.z - t > 1", "ML402", 7, "cannot subtract a duration (s) from a length (m)"),
        ("pose.z * pose.z > 1 m", "ML402", 16, None),
        ("pose.yaw < 2 m", "ML402", 9, "cannot compare an angle (rad) with a length (m)"),
        ("battery.percent < 3 V", "ML402", 16, None),
        ("max(pose.z, 2 N) > 1", "ML402", 12, None),
        ("norm(velocity.x, pose.z) > 1", "ML402", 17, None),
        ("estimator.contact_force > $height", "ML402", 24, None),
        ("pose.z", "ML404", 0, "a guard must be true or false; got a length (m)"),
        ("1 + 2", "ML404", 0, "a guard must be true or false; got a number"),
        ("autopilot.armed > 1", "ML404", 16,
         "cannot compare a boolean (true/false) with a number"),
        ("1 == autopilot.armed", "ML404", 2, None),
        ("autopilot.armed < arm.powered", "ML404", 16, "'<' needs numbers; got booleans"),
        ("pose.z > 1 m and 5", "ML404", 17, None),
        ("t and true", "ML404", 0, "'and' needs true or false on both sides; got a duration (s)"),
        ("true or speed", "ML404", 8, None),
        ("not pose.z", "ML404", 4, "'not' needs true or false; got a length (m)"),
        ("-autopilot.armed", "ML404", 1, None),
        ("autopilot.armed + 1 > 2", "ML404", 0, None),
        ("abs(autopilot.armed) > 1", "ML404", 4, None),
        ("pose.z / 0 > 1", "ML404", 7, "division by zero"),
        ("pose.z > 1 m for 2 m", "ML404", 17, None),
        ("pose.z > 1 m for 0 s", "ML404", 17, None),
        ("pose.z > 1 m for -2 s", "ML404", 17,
         "the 'for' duration must be longer than zero; got -2 s"),
        ("pose.z > 1 m for t", "ML404", 17, None),
        ("pose.z > 1 m for true", "ML404", 17, None),
        ("pose.z > 1 m for $height", "ML404", 17, None),
        ("pose.z > 1 m for $strict", "ML404", 17, None),
        ("$nope > t", "ML406", 0, "unknown parameter '$nope'"),
        ("t > 1 and $hieght > pose.z", "ML406", 10, None),
        ("in_state(Nowhere)", "ML407", 9, "unknown state 'Nowhere' in in_state()"),
        ("t > 1 or in_state('Approach')", "ML407", 18, None),
    ],
)
def test_check_errors(text: str, code: str, offset: int, message: str | None) -> None:
    errors = check_errors(text)
    assert [(error.code, error.offset) for error in errors] == [(code, offset)], [
        str(error) for error in errors
    ]
    if message is not None:
        assert errors[0].message == message


def test_unknown_signal_did_you_mean() -> None:
    (error,) = check_errors("batery.percent < 25 %")
    assert error.hint == "did you mean 'battery.percent'?"
    assert error.length == len("batery.percent")
    (error,) = check_errors("pose.q > 1 m")
    assert error.hint is not None and "'pose.x'" in error.hint and " or " in error.hint


def test_unknown_signal_special_hints() -> None:
    assert check_errors("gain > 1")[0].hint == "did you mean the parameter '$gain'?"
    assert "lower case" in (check_errors("True")[0].hint or "")
    assert "function" in (check_errors("abs > 1")[0].hint or "")


def test_unknown_param_hints() -> None:
    assert check_errors("$hieght > pose.z")[0].hint == "did you mean '$height'?"
    assert "without '$'" in (check_errors("$pose.z > 1")[0].hint or "")


def test_dimension_mismatch_hint_names_expected_unit() -> None:
    (error,) = check_errors("estimator.contact_force > 2 m")
    assert error.hint is not None and "N" in error.hint


def test_unknown_state_has_hint_and_missing_resolver() -> None:
    (error,) = check_errors("in_state(Nowhere)")
    assert error.hint
    result, errors = check_guard("in_state(Hover)", signals=S)
    assert result is None and [error.code for error in errors] == ["ML407"]


def test_collects_several_errors_at_once() -> None:
    text = ("batery.percent < 25 % and estimator.contact_force > 2 m "
            "or $nope > t and in_state(Nowhere) and not speed for 3 m")
    errors = check_errors(text)
    assert [(error.code, error.offset) for error in errors] == [
        ("ML401", 0),
        ("ML402", 50),
        ("ML406", 59),
        ("ML407", 82),
        ("ML404", 99),
        ("ML404", 109),
    ]


def test_no_cascading_errors() -> None:
    # One unknown signal must not also produce dimension or type errors further up the tree.
    assert [error.code for error in check_errors("nosuch + 1 m > 2 N")] == ["ML401"]
    assert [error.code for error in check_errors("not nosuch")] == ["ML401"]
    assert [error.code for error in check_errors("abs(nosuch) > 1 and $nope")] == [
        "ML401", "ML406"]


def test_bad_parameter_values() -> None:
    params: dict[str, Any] = {"text": "hello", "nan": float("nan"), "none": None}
    for name in params:
        (error,) = check_errors(f"pose.z > ${name}", params=params)
        assert error.code == "ML404"


def test_bare_number_param_adapts_like_a_literal() -> None:
    assert compiled("pose.z > $h for $d", params={"h": 2, "d": 1.5}).hold_s == 1.5


@pytest.mark.parametrize(
    ("text", "hold"),
    [
        ("t > 1 s for 2 s", 2.0),
        ("t > 1 s for 500 ms", 0.5),
        ("t > 1 s for 1 min", 60.0),
        ("t > 1 s for $hold", 0.5),
        ("t > 1 s for 2", 2.0),
        ("t > 1 s for 1 s + 500 ms", 1.5),
        ("t > 1 s", None),
    ],
)
def test_hold_seconds(text: str, hold: float | None) -> None:
    assert compiled(text).hold_s == hold


def test_hold_errors_have_hints() -> None:
    (error,) = check_errors("t > 1 s for -2 s")
    assert error.hint is not None and "positive" in error.hint
    (error,) = check_errors("t > 1 s for 2 m")
    assert error.message == ("the 'for' duration must be a duration like '2 s' or a "
                             "$parameter; got a length (m)")


# --- evaluation ------------------------------------------------------------------------------

SAMPLE = {
    "t": 12.0,
    "state.time_s": 3.0,
    "battery.percent": 40.0,
    "battery.voltage": 15.2,
    "autopilot.sdk_mode": True,
    "autopilot.armed": True,
    "pose.x": 3.0,
    "pose.y": -4.0,
    "pose.z": 1.2,
    "pose.yaw": -1.0,
    "velocity.x": 0.1,
    "velocity.y": 0.2,
    "velocity.z": -0.2,
    "speed": 0.3,
    "arm.powered": False,
    "gripper.engaged": False,
    "camera.markers_visible": 2,
    "estimator.contact_force": 3.5,
    "estimator.thrust_gain": 0.9,
}


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("pose.z > 1 m", True),
        ("pose.z > 120 cm", False),
        ("pose.z >= 1.2 m", True),
        ("pose.z <= 1.2", True),
        ("pose.z < 1.2 m", False),
        ("pose.z == 1.2 m", True),
        ("pose.z != 1.2 m", False),
        ("battery.percent < 25 %", False),
        ("battery.percent < 50", True),
        ("battery.voltage > 15 V", True),
        ("t > 10 s and state.time_s < 5 s", True),
        ("t > 20 s or state.time_s >= 3 s", True),
        ("t > 20 s or state.time_s > 3 s", False),
        ("not gripper.engaged", True),
        ("not not gripper.engaged", False),
        ("autopilot.sdk_mode and autopilot.armed", True),
        ("autopilot.sdk_mode and arm.powered", False),
        ("autopilot.armed == true", True),
        ("arm.powered != false", False),
        ("autopilot.armed == arm.powered", False),
        ("camera.markers_visible >= 2", True),
        ("camera.markers_visible > 2", False),
        ("abs(pose.yaw) < 90 deg", True),
        ("abs(pose.yaw) < 45 deg", False),
        ("pose.yaw < -50 deg", True),
        ("-pose.yaw > 0.5 rad", True),
        ("min(pose.x, pose.y) < -3 m", True),
        ("max(pose.x, pose.y, pose.z) == 3 m", True),
        ("norm(pose.x, pose.y) == 5 m", True),
        ("abs(norm(velocity.x, velocity.y, velocity.z) - 0.3 m/s) < 1e-12", True),
        ("norm(pose.y) == 4 m", True),
        ("pose.x + pose.y == -1 m", True),
        ("pose.x - pose.y == 7 m", True),
        ("pose.x * 2 == 6 m", True),
        ("pose.x / 2 == 1.5 m", True),
        ("pose.x / t == 0.25 m/s", True),
        ("2 + 3 * 4 == 14", True),
        ("(2 + 3) * 4 == 20", True),
        ("10 - 4 - 3 == 3", True),
        ("12 / 3 / 2 == 2", True),
        ("estimator.contact_force > 3 N and estimator.thrust_gain < 1", True),
        ("speed < 0.3 m/s", False),
        ("t > 11.5 s and not arm.powered or pose.z > 5 m", True),
        ("pose.z > 5 m or t > 11.5 s and not arm.powered", True),
        ("(pose.z > 5 m or t > 11.5 s) and arm.powered", False),
        ("true", True),
        ("false", False),
        ("1 < 2", True),
        ("pose.z > $height", False),
        ("pose.z > $gain * 0.5 m", True),
        ("$strict and pose.x > 1 m", True),
    ],
)
def test_evaluate_samples(text: str, expected: bool) -> None:
    result = evaluate(text, SAMPLE)
    assert result is expected


def test_in_state_evaluation() -> None:
    guard = compiled("in_state(Grasp) and gripper.engaged")
    env = GuardEnv({"gripper.engaged": True}, frozenset({"mission.Approach.Grasp"}))
    assert guard.evaluate(env) is True
    assert guard.evaluate(GuardEnv({"gripper.engaged": True}, {"mission.Hover"})) is False
    assert compiled("in_state(Hover)").evaluate(GuardEnv({}, ["mission.Hover"])) is True


class RecordingSignals(Mapping[str, float | int | bool]):
    """A signal table that remembers which names were read."""

    def __init__(self, table: dict[str, float | int | bool]) -> None:
        self.table = table
        self.reads: list[str] = []

    def __getitem__(self, name: str) -> float | int | bool:
        self.reads.append(name)
        return self.table[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.table)

    def __len__(self) -> int:
        return len(self.table)


@pytest.mark.parametrize(
    ("text", "values", "expected", "reads"),
    [
        ("pose.z > 1 m and speed < 1 m/s", {"pose.z": 0.0}, False, ["pose.z"]),
        ("pose.z > 1 m and speed < 1 m/s", {"pose.z": 2.0, "speed": 0.5}, True,
         ["pose.z", "speed"]),
        ("pose.z > 1 m or speed < 1 m/s", {"pose.z": 2.0}, True, ["pose.z"]),
        ("pose.z > 1 m or speed < 1 m/s", {"pose.z": 0.0, "speed": 2.0}, False,
         ["pose.z", "speed"]),
        ("autopilot.armed and (t > 1 s or t < 0 s)", {"autopilot.armed": False}, False,
         ["autopilot.armed"]),
        ("not autopilot.armed or t > 1 s", {"autopilot.armed": False}, True,
         ["autopilot.armed"]),
    ],
)
def test_and_or_short_circuit(text: str, values: dict[str, float | int | bool],
                              expected: bool, reads: list[str]) -> None:
    signals = RecordingSignals(values)
    assert compiled(text).evaluate(GuardEnv(signals)) is expected
    assert signals.reads == reads


def test_missing_signal_raises_signal_missing() -> None:
    guard = compiled("pose.z > 1 m and speed < 1 m/s")
    with pytest.raises(SignalMissing) as caught:
        guard.evaluate(GuardEnv({"pose.z": 2.0}))
    assert caught.value.name == "speed"
    assert isinstance(caught.value, KeyError)
    assert str(caught.value) == "signal 'speed' is not available"


def test_division_by_zero_at_runtime() -> None:
    guard = compiled("pose.z / state.time_s > 1 m/s")
    assert guard.evaluate(GuardEnv({"pose.z": 2.0, "state.time_s": 1.0})) is True
    with pytest.raises(GuardRuntimeError, match="division by zero"):
        guard.evaluate(GuardEnv({"pose.z": 2.0, "state.time_s": 0.0}))
    with pytest.raises(GuardRuntimeError):
        compiled("camera.markers_visible / camera.markers_visible > 0").evaluate(
            GuardEnv({"camera.markers_visible": 0}))


def test_bad_signal_value_type_is_a_runtime_error() -> None:
    guard = compiled("pose.z > 1 m")
    with pytest.raises(GuardRuntimeError):
        guard.evaluate(GuardEnv({"pose.z": None}))  # type: ignore[dict-item]


def test_evaluate_returns_real_bools() -> None:
    guard = compiled("autopilot.armed and arm.powered")
    assert guard.evaluate(GuardEnv({"autopilot.armed": 1, "arm.powered": 1})) is True
    assert guard.evaluate(GuardEnv({"autopilot.armed": 0, "arm.powered": 1})) is False


def test_any_object_with_the_two_attributes_is_an_environment() -> None:
    env = SimpleNamespace(signals={"t": 5.0}, active_states={"mission.Hover"})
    assert compiled("t > 1 s and in_state(Hover)").evaluate(env) is True  # type: ignore[arg-type]


def test_custom_catalogue_signals() -> None:
    catalogue = S.merge([SignalSpec("grasp.force", SignalType.FLOAT, "N", "", "behavior:grasp")])
    guard = compiled("grasp.force > 2 N", signals=catalogue)
    assert guard.evaluate(GuardEnv({"grasp.force": 3.0})) is True
    assert [error.code for error in check_errors("grasp.force > 2 N")] == ["ML401"]


def test_never_uses_eval_exec_or_compile(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("guards must not call eval/exec/compile")

    for name in ("eval", "exec", "compile", "__import__"):
        monkeypatch.setattr(builtins, name, forbidden)
    result, errors = check_guard(
        "abs(pose.yaw) < 10 deg and norm(pose.x, pose.y) < $r for 2 s",
        signals=S, params={"r": 3.0}, resolve_state=resolve,
    )
    assert errors == [] and result is not None
    assert result.evaluate(GuardEnv({"pose.yaw": 0.0, "pose.x": 1.0, "pose.y": 1.0})) is True
    with pytest.raises(GuardError):
        parse_guard("__import__('os').system('true')")


def test_evaluation_is_repeatable_and_stateless() -> None:
    guard = compiled("pose.z > 1 m")
    for height, expected in [(2.0, True), (0.5, False), (1.5, True), (1.0, False)]:
        assert guard.evaluate(GuardEnv({"pose.z": height})) is expected


# --- GuardError ------------------------------------------------------------------------------


def test_guard_error_attributes_and_str() -> None:
    error = parse_error("pose.z > 1 m and")
    assert isinstance(error, Exception)
    assert error.code == "ML400" and error.hint is None and error.length == 0
    assert str(error) == ("ML400 at offset 16: expected an expression after 'and', "
                          "found end of guard")
    assert "hint: " in str(parse_error("a < b < c"))


def test_guard_error_render() -> None:
    line = "\testimator.contact_force > 2 parsecs"
    text = "pose.z > 1 m and\n" + line
    error = parse_error(text)
    # The tab is kept in the padding so the caret lines up whatever the tab width.
    pad = "\t" + " " * (line.index("parsecs") - 1)
    assert error.render(text) == (
        "ML405: unknown unit 'parsecs'\n"
        f"  {line}\n"
        f"  {pad}^^^^^^^\n"
        f"  hint: {error.hint}"
    )
    assert parse_error("x >").render("x >") == (
        "ML400: expected an expression after '>', found end of guard\n  x >\n     ^")


def test_guard_error_pickles() -> None:
    error = parse_error("a < b < c")
    copy = pickle.loads(pickle.dumps(error))
    assert (copy.code, copy.message, copy.offset, copy.hint, copy.length) == (
        error.code, error.message, error.offset, error.hint, error.length)


# --- property-based --------------------------------------------------------------------------

GUARD_ALPHABET = st.sampled_from(
    list("abcdefmnstxyz_.$()'\" <>=!+-*/,%^0123456789e²·µ\n\t") + ["é", "\x00", "∞"]
)
TOKENS = st.sampled_from(
    ["pose.z", "t", "speed", "autopilot.armed", "gripper.engaged", "battery.percent", "$height",
     "$gain", "$strict", "$nope", "nosuch", "1", "2.5", "0", "-", "+", "*", "/", "<", "<=", ">",
     ">=", "==", "!=", "(", ")", ",", "and", "or", "not", "for", "true", "false", "m", "s",
     "ms", "%", "deg", "N", "m/s", "abs", "min", "max", "norm", "in_state", "Hover", "'Land'",
     "__class__", ".", "open", "e3", "1e400", "^2"]
)
guard_texts = st.one_of(
    st.text(max_size=60),
    st.text(GUARD_ALPHABET, max_size=60),
    st.lists(TOKENS, max_size=20).map(" ".join),
    st.lists(TOKENS, max_size=20).map("".join),
)


def full_environment(draw: Callable[[st.SearchStrategy[Any]], Any]) -> GuardEnv:
    values: dict[str, float | int | bool] = {}
    for name, spec in S.items():
        if spec.type is SignalType.BOOL:
            values[name] = draw(st.booleans())
        elif spec.type is SignalType.INT:
            values[name] = draw(st.integers(-5, 5))
        else:
            values[name] = draw(st.floats(-1e3, 1e3) | st.sampled_from([0.0, 1.0]))
    return GuardEnv(values, frozenset(draw(st.sets(st.sampled_from(list(STATES.values()))))))


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(guard_texts, st.data())
def test_random_text_only_ever_raises_guard_error(text: str, data: st.DataObject) -> None:
    try:
        guard = parse_guard(text)
    except GuardError as error:
        assert 0 <= error.offset <= len(text)
        assert error.code in {"ML400", "ML403", "ML405"}
        return
    result, errors = check_guard(guard, signals=S, params=PARAMS, resolve_state=resolve)
    assert all(isinstance(error, GuardError) for error in errors)
    assert all(0 <= error.offset <= len(text) for error in errors)
    assert (result is None) == bool(errors)
    if result is not None:
        try:
            outcome = result.evaluate(full_environment(data.draw))
        except GuardRuntimeError:
            return
        assert isinstance(outcome, bool)


# Well-typed arithmetic: each strategy yields (guard text, reference function of the signal
# table). The reference mirrors the guard's float operations in the same order, so results
# must match exactly, not approximately.
Ref = Callable[[Mapping[str, float]], float]
LENGTH_SIGNALS = ["pose.x", "pose.y", "pose.z"]
literal_values = st.floats(min_value=0.0, max_value=1e4, allow_nan=False)


def scalar_leaf() -> st.SearchStrategy[tuple[str, Ref]]:
    return literal_values.map(lambda value: (repr(value), lambda env: value))


def length_leaf() -> st.SearchStrategy[tuple[str, Ref]]:
    signals = st.sampled_from(LENGTH_SIGNALS).map(
        lambda name: (name, lambda env: env[name]))
    metres = literal_values.map(lambda value: (f"{value!r} m", lambda env: value))
    return signals | metres


def combine_lengths(children: st.SearchStrategy[tuple[str, Ref]]
                    ) -> st.SearchStrategy[tuple[str, Ref]]:
    pairs = st.tuples(children, children)
    scaled = st.tuples(children, scalar_leaf())

    def add(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        return f"({a} + {b})", lambda env: fa(env) + fb(env)

    def sub(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        return f"({a} - {b})", lambda env: fa(env) - fb(env)

    def ratio(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        # (a / b) is dimensionless; multiplying by a keeps the result a length.
        return f"(({a} / {b}) * {a})", lambda env: (fa(env) / fb(env)) * fa(env)

    def minimum(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        return f"min({a}, {b})", lambda env: min(fa(env), fb(env))

    def maximum(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        return f"max({a}, {b})", lambda env: max(fa(env), fb(env))

    def norm(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (b, fb) = pair
        return f"norm({a}, {b})", lambda env: math.hypot(fa(env), fb(env))

    def times(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (k, fk) = pair
        return f"({k} * {a})", lambda env: fk(env) * fa(env)

    def divided(pair: tuple[tuple[str, Ref], tuple[str, Ref]]) -> tuple[str, Ref]:
        (a, fa), (k, fk) = pair
        return f"({a} / {k})", lambda env: fa(env) / fk(env)

    def negate(child: tuple[str, Ref]) -> tuple[str, Ref]:
        a, fa = child
        return f"-{a}", lambda env: -fa(env)

    def absolute(child: tuple[str, Ref]) -> tuple[str, Ref]:
        a, fa = child
        return f"abs({a})", lambda env: abs(fa(env))

    return st.one_of(
        pairs.map(add), pairs.map(sub), pairs.map(ratio), pairs.map(minimum),
        pairs.map(maximum), pairs.map(norm), scaled.map(times), scaled.map(divided),
        children.map(negate), children.map(absolute),
    )


length_exprs = st.recursive(length_leaf(), combine_lengths, max_leaves=12)
signal_values = st.fixed_dictionaries(
    {name: st.floats(-1e3, 1e3) | st.just(0.0) for name in LENGTH_SIGNALS}
)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(length_exprs, signal_values)
def test_arithmetic_matches_reference(expr: tuple[str, Ref], values: dict[str, float]) -> None:
    text, reference = expr
    try:
        expected = reference(values)
    except ZeroDivisionError:
        expected = None
    if expected is not None:
        assume(math.isfinite(expected))
        guard_text = f"{text} == {expected!r}"
    else:
        guard_text = f"{text} == 0"
    result, errors = check(guard_text)
    if expected is None:
        # Division by a literal zero is found by the checker; by a zero signal, at runtime.
        if errors:
            assert all(error.message == "division by zero" for error in errors)
            return
        assert result is not None
        with pytest.raises(GuardRuntimeError):
            result.evaluate(GuardEnv(values))
        return
    assert errors == [], [str(error) for error in errors]
    assert result is not None
    env = GuardEnv(values)
    assert result.evaluate(env) is True, (guard_text, values)
    assert compiled(f"{text} != {expected!r}").evaluate(env) is False
