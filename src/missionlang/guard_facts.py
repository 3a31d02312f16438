"""What the linter can know about a guard from the mission variables a path has set.

A path through a mission sets variables with ``set`` and ``clear`` actions. Where those values
are constants, a guard over them can be decided before the mission flies: ``not var.aborted``
is false on every path that ran ``set: {aborted: true}``. :func:`truth` gives ``True``,
``False`` or ``None`` (not known: it reads a signal, an unknown variable, a function) for a
guard's condition; :func:`apply_actions` updates what a path knows. Used by the linter's rule
L013 (a safety path that can end in success). Imports the guard parser's node types and the
IR only.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from typing import Any

from missionlang import ir
from missionlang.guards import (
    BinOp,
    Boolean,
    Compare,
    Expr,
    GuardError,
    Logic,
    Name,
    Neg,
    Not,
    Number,
    Param,
    parse_guard,
)

__all__ = ["Known", "apply_actions", "guard_truth", "truth"]

Known = Mapping[str, float | bool]  # variable name -> its value on the path

_COMPARE: dict[str, Callable[[Any, Any], bool]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
    "==": operator.eq, "!=": operator.ne,
}
_ARITH: dict[str, Callable[[float, float], float]] = {
    "+": operator.add, "-": operator.sub, "*": operator.mul,
}


def _value(e: Expr, known: Known, params: Mapping[str, Any]) -> float | bool | None:
    if isinstance(e, Boolean):
        return e.value
    if isinstance(e, Number):
        return e.value
    if isinstance(e, Name):
        if e.name.startswith("var."):
            return known.get(e.name[4:])
        return None
    if isinstance(e, Param):
        value = params.get(e.name)
        return value if isinstance(value, (int, float, bool)) else None
    if isinstance(e, Neg):
        v = _value(e.operand, known, params)
        return -v if isinstance(v, (int, float)) and not isinstance(v, bool) else None
    if isinstance(e, BinOp) and e.op in _ARITH:
        a, b = _value(e.left, known, params), _value(e.right, known, params)
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) \
                and not isinstance(a, bool) and not isinstance(b, bool):
            return _ARITH[e.op](a, b)
        return None
    t = truth(e, known, params)
    return t


def truth(e: Expr, known: Known, params: Mapping[str, Any]) -> bool | None:
    """Whether the condition ``e`` holds on every path with these variable values: True,
    False, or None when that cannot be known before the mission flies."""
    if isinstance(e, Not):
        inner = truth(e.operand, known, params)
        return None if inner is None else not inner
    if isinstance(e, Logic):
        a, b = truth(e.left, known, params), truth(e.right, known, params)
        if e.op == "and":
            if a is False or b is False:
                return False
            return True if a is True and b is True else None
        if a is True or b is True:
            return True
        return False if a is False and b is False else None
    if isinstance(e, Compare) and e.op in _COMPARE:
        x, y = _value(e.left, known, params), _value(e.right, known, params)
        if x is None or y is None or isinstance(x, bool) != isinstance(y, bool):
            return None
        return bool(_COMPARE[e.op](x, y))
    if isinstance(e, (Boolean, Name, Param)):
        v = _value(e, known, params)
        return v if isinstance(v, bool) else None
    return None


def guard_truth(guard: ir.Guard | None, known: Known, params: Mapping[str, Any]
                ) -> bool | None:
    """:func:`truth` of a compiled guard's condition (no guard: True). A ``for`` hold does not
    change what is known: a condition that is false on the path never holds for long."""
    if guard is None:
        return True
    try:
        parsed = parse_guard(guard.text)
    except GuardError:
        return None
    return truth(parsed.expr, known, params)


def apply_actions(actions: tuple[ir.Action, ...], known: dict[str, float | bool],
                  variables: Mapping[str, ir.Variable]) -> None:
    """What ``set`` and ``clear`` actions do to the known values (an expression's value is not
    known, so the variable is forgotten)."""
    for action in actions:
        if action.name == "set" and isinstance(action.args, Mapping):
            for name, value in action.args.items():
                if isinstance(value, (bool, int, float)):
                    known[name] = value
                else:
                    known.pop(name, None)
        elif action.name == "clear":
            names = (action.args,) if isinstance(action.args, str) else action.args
            for name in names:
                if name in variables:
                    known[name] = variables[name].value
