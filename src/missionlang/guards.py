"""Guard expressions: lexing, parsing, checking and compiling mission transition conditions.

This module owns the guard language (``pose.z > 1.5 m and not gripper.engaged for 500 ms``):
a hand-written lexer, a Pratt parser producing frozen AST nodes with source offsets, a checker
that resolves names against a :class:`~missionlang.signals.SignalCatalogue` and mission
parameters and infers types and dimensions while collecting every problem, and a compiler that
turns the checked AST into nested Python closures. User text is never handed to eval, exec or
compile; only the whitelisted functions below can be called.

It depends only on the standard library, :mod:`missionlang.units` and
:mod:`missionlang.signals`; it must not import yaml, jsonschema, numpy, or any later pipeline
stage (loader, schema, compiler, CLI).
"""

from __future__ import annotations

import difflib
import math
import operator
import string
from collections.abc import Callable, Container, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from types import MappingProxyType
from typing import Any, TypeAlias, cast

from missionlang.signals import SignalCatalogue, SignalType
from missionlang.units import DIMENSIONLESS, TIME, Dim, Quantity, UnitError, describe

__all__ = [
    "FUNCTIONS",
    "KEYWORDS",
    "BinOp",
    "Boolean",
    "Call",
    "CheckedGuard",
    "CheckedValue",
    "Compare",
    "check_value",
    "Expr",
    "Guard",
    "GuardEnv",
    "GuardError",
    "GuardRuntimeError",
    "InState",
    "Logic",
    "Name",
    "Neg",
    "Not",
    "Number",
    "Param",
    "SignalMissing",
    "check_guard",
    "parse_guard",
]

SYNTAX_ERROR = "ML400"
UNKNOWN_SIGNAL = "ML401"
DIMENSION_MISMATCH = "ML402"
FORBIDDEN = "ML403"
TYPE_ERROR = "ML404"
UNKNOWN_UNIT = "ML405"
UNKNOWN_PARAM = "ML406"
UNKNOWN_STATE = "ML407"

KEYWORDS: frozenset[str] = frozenset({"and", "or", "not", "for", "true", "false"})
FUNCTIONS: tuple[str, ...] = ("abs", "min", "max", "norm", "in_state")
_FUNCTION_HINT = "allowed functions: " + ", ".join(f"{name}()" for name in FUNCTIONS)

# Parser recursion grows with nesting (parentheses, prefix operators) and checker/closure
# recursion with AST depth; both are capped well inside Python's recursion limit so hostile
# input yields a GuardError rather than a RecursionError.
_MAX_NESTING = 60
_MAX_DEPTH = 100


class GuardError(Exception):
    """A problem in a guard's text, located by a 0-based character ``offset`` into it."""

    def __init__(
        self, code: str, message: str, offset: int, hint: str | None = None, length: int = 1
    ) -> None:
        super().__init__(code, message, offset, hint, length)
        self.code = code
        self.message = message
        self.offset = offset
        self.hint = hint
        self.length = length

    def __str__(self) -> str:
        text = f"{self.code} at offset {self.offset}: {self.message}"
        return f"{text} (hint: {self.hint})" if self.hint else text

    def render(self, text: str) -> str:
        """The message with the offending line of ``text`` and a caret underline."""
        start = text.rfind("\n", 0, self.offset) + 1
        end = text.find("\n", self.offset)
        line = text[start : len(text) if end < 0 else end]
        column = self.offset - start
        # Reuse tabs from the line so the caret lines up however tabs are displayed.
        pad = "".join("\t" if char == "\t" else " " for char in line[:column])
        underline = "^" * max(1, min(self.length, len(line) - column))
        lines = [f"{self.code}: {self.message}", f"  {line}", f"  {pad}{underline}"]
        if self.hint:
            lines.append(f"  hint: {self.hint}")
        return "\n".join(lines)


class GuardRuntimeError(Exception):
    """A guard could not be evaluated (division by zero, a non-numeric signal value...)."""


class SignalMissing(KeyError):
    """A guard read a signal the runtime environment does not currently provide."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name

    def __str__(self) -> str:
        return f"signal '{self.name}' is not available"


# ---------------------------------------------------------------------------------------------
# AST


@dataclass(frozen=True, slots=True)
class Number:
    """A numeric literal; ``value`` is SI. Without a unit it adopts its neighbour's dimension."""

    value: float
    dim: Dim
    has_unit: bool
    text: str
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Boolean:
    value: bool
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Param:
    """A ``$name`` mission parameter reference (``name`` excludes the ``$``)."""

    name: str
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Name:
    """A (possibly dotted) signal name."""

    name: str
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Neg:
    operand: Expr
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Not:
    operand: Expr
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class BinOp:
    """Arithmetic ``+ - * /``; ``op_offset`` locates the operator for error messages."""

    op: str
    left: Expr
    right: Expr
    op_offset: int
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Compare:
    op: str
    left: Expr
    right: Expr
    op_offset: int
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Logic:
    """``and`` / ``or``, evaluated with short-circuit."""

    op: str
    left: Expr
    right: Expr
    op_offset: int
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class Call:
    """A call of one of abs, min, max, norm."""

    func: str
    args: tuple[Expr, ...]
    offset: int
    length: int


@dataclass(frozen=True, slots=True)
class InState:
    """``in_state(name)``; ``state`` is the name as written (unquoted)."""

    state: str
    offset: int
    length: int


Expr: TypeAlias = (
    Number | Boolean | Param | Name | Neg | Not | BinOp | Compare | Logic | Call | InState
)


@dataclass(frozen=True, slots=True)
class Guard:
    """A parsed guard: the condition and the optional ``for`` hold duration expression."""

    expr: Expr
    hold: Expr | None
    text: str


# ---------------------------------------------------------------------------------------------
# Lexer

_DIGITS = frozenset(string.digits)
_IDENT_START = frozenset(string.ascii_letters + "_")
_IDENT_CHARS = frozenset(string.ascii_letters + string.digits + "_")
_UNIT_START = _IDENT_START | frozenset("%µμ")
_UNIT_CHARS = _IDENT_CHARS | frozenset("µμ")
_UNIT_JOINERS = frozenset("*·⋅/")
_TWO_CHAR_OPS = frozenset({"<=", ">=", "==", "!="})
_ONE_CHAR_OPS = frozenset("<>+-*/(),")
_MISTAKES = {
    "**": "powers are not supported; multiply instead, e.g. 'x * x'",
    "&&": "write 'and'",
    "||": "write 'or'",
    "=": "write '==' to compare",
    "!": "write 'not' to negate, or '!=' to compare",
    "&": "write 'and'",
    "|": "write 'or'",
    "^": "powers are not supported; exponents belong to units only, e.g. '9.81 m/s^2'",
    "%": "a percentage is written after a number, e.g. '25 %'",
}


@dataclass(frozen=True, slots=True)
class _Token:
    kind: str  # "num", "name", "param", "str", "op", "kw" or "eof"
    text: str
    offset: int
    length: int
    value: float = 0.0
    dim: Dim = DIMENSIONLESS
    has_unit: bool = False

    def describe(self) -> str:
        return "end of guard" if self.kind == "eof" else f"'{self.text}'"


def _check_identifier(word: str, offset: int) -> None:
    if word.startswith("_") or "__" in word:
        raise GuardError(
            FORBIDDEN,
            "names beginning with an underscore are not allowed",
            offset,
            "guards can only read declared signals, $parameters and the allowed functions",
            len(word),
        )


class _Lexer:
    def __init__(self, text: str) -> None:
        self.text = text
        self.size = len(text)
        self.tokens: list[_Token] = []

    def _char(self, index: int) -> str:
        return self.text[index] if index < self.size else ""

    def run(self) -> list[_Token]:
        pos = 0
        text = self.text
        while pos < self.size:
            char = text[pos]
            if char.isspace():
                pos += 1
            elif char in _DIGITS or (char == "." and self._char(pos + 1) in _DIGITS):
                pos = self._number(pos)
            elif char in _IDENT_START:
                pos = self._name(pos)
            elif char == "$":
                pos = self._param(pos)
            elif char in "'\"":
                pos = self._string(pos)
            else:
                pos = self._operator(pos)
        self.tokens.append(_Token("eof", "", self.size, 0))
        return self.tokens

    def _scan_segment(self, pos: int) -> int:
        while pos < self.size and self.text[pos] in _IDENT_CHARS:
            pos += 1
        return pos

    def _scan_digits(self, pos: int) -> int:
        while pos < self.size and self.text[pos] in _DIGITS:
            pos += 1
        return pos

    def _number(self, start: int) -> int:
        pos = self._scan_digits(start)
        if self._char(pos) == ".":
            pos = self._scan_digits(pos + 1)
        if self._char(pos) in ("e", "E"):
            probe = pos + 1
            if self._char(probe) in ("+", "-"):
                probe += 1
            # "5e" with no digits is not an exponent: the "e..." is then read as a unit.
            if self._char(probe) in _DIGITS:
                pos = self._scan_digits(probe)
        number_text = self.text[start:pos]
        value = float(number_text)
        if not math.isfinite(value):
            raise GuardError(SYNTAX_ERROR, f"number '{number_text}' is too large", start,
                             length=pos - start)
        unit_start = pos
        while unit_start < self.size and self.text[unit_start].isspace():
            unit_start += 1
        if not self._unit_follows(unit_start):
            self.tokens.append(_Token("num", number_text, start, pos - start, value))
            return pos
        unit_end = self._scan_unit(unit_start)
        unit_text = self.text[unit_start:unit_end]
        self._check_unit_names(unit_text, unit_start)
        try:
            quantity = Quantity.of(value, unit_text)
        except UnitError as error:
            at = unit_start + (error.offset or 0)
            hint = error.hint
            if self._char(unit_end) in (".", "("):
                # "2 pose.x" reads "pose" as a unit; say how to multiply instead.
                hint = "a word right after a number is read as its unit; use '*' to multiply"
            raise GuardError(UNKNOWN_UNIT, error.message, at, hint, unit_end - at) from None
        self.tokens.append(
            _Token("num", self.text[start:unit_end], start, unit_end - start, quantity.value,
                   quantity.dim, True)
        )
        return unit_end

    def _unit_follows(self, pos: int) -> bool:
        char = self._char(pos)
        if char not in _UNIT_START:
            return False
        if char in _IDENT_START:
            word = self.text[pos : self._scan_segment(pos)]
            # Keywords end a number ("t > 5 and ..."), they are never units.
            if word in KEYWORDS:
                return False
        return True

    def _scan_unit(self, pos: int) -> int:
        pos = self._scan_factor(pos)
        # A joiner continues the unit only when a unit factor follows it directly, so that
        # "2 m/s" is one quantity while "4 m/2" divides "4 m" by two.
        while self._char(pos) in _UNIT_JOINERS and self._char(pos + 1) in _UNIT_START:
            pos = self._scan_factor(pos + 1)
        return pos

    def _scan_factor(self, pos: int) -> int:
        if self._char(pos) == "%":
            pos += 1
        else:
            while pos < self.size and self.text[pos] in _UNIT_CHARS:
                pos += 1
        if self._char(pos) in ("²", "³"):
            return pos + 1
        if self._char(pos) == "^":
            pos += 1
            if self._char(pos) in ("+", "-"):
                pos += 1
            pos = self._scan_digits(pos)
        return pos

    def _check_unit_names(self, unit_text: str, start: int) -> None:
        position = 0
        for index, char in enumerate(unit_text + "/"):
            if char in _UNIT_JOINERS:
                _check_identifier(unit_text[position:index], start + position)
                position = index + 1

    def _name(self, start: int) -> int:
        pos = self._scan_segment(start)
        word = self.text[start:pos]
        _check_identifier(word, start)
        if word in KEYWORDS:
            self.tokens.append(_Token("kw", word, start, pos - start))
            return pos
        while self._char(pos) == ".":
            segment_start = pos + 1
            if self._char(segment_start) not in _IDENT_START:
                found = self._char(segment_start)
                raise GuardError(
                    SYNTAX_ERROR,
                    "expected a name after '.', found "
                    + (f"'{found}'" if found else "end of guard"),
                    segment_start,
                    length=1 if found else 0,
                )
            pos = self._scan_segment(segment_start)
            _check_identifier(self.text[segment_start:pos], segment_start)
        self.tokens.append(_Token("name", self.text[start:pos], start, pos - start))
        return pos

    def _param(self, start: int) -> int:
        if self._char(start + 1) not in _IDENT_START:
            found = self._char(start + 1)
            raise GuardError(
                SYNTAX_ERROR,
                "expected a parameter name right after '$', found "
                + (f"{found!r}" if found else "end of guard"),
                start,
            )
        # Dotted parameter names are lexed like signal names so that "$pose.z" reaches the
        # checker, whose hint says to drop the '$', instead of failing on the '.'.
        pos = self._name(start + 1)
        name = self.tokens.pop()
        if name.kind != "name":
            raise GuardError(SYNTAX_ERROR, f"'{name.text}' is a keyword, not a parameter name",
                             start, length=pos - start)
        self.tokens.append(_Token("param", name.text, start, pos - start))
        return pos

    def _string(self, start: int) -> int:
        quote = self.text[start]
        end = self.text.find(quote, start + 1)
        if end < 0:
            raise GuardError(SYNTAX_ERROR, "unterminated string", start,
                             f"close it with {quote}", self.size - start)
        self.tokens.append(_Token("str", self.text[start + 1 : end], start, end + 1 - start))
        return end + 1

    def _operator(self, start: int) -> int:
        pair = self.text[start : start + 2]
        if pair in _TWO_CHAR_OPS:
            self.tokens.append(_Token("op", pair, start, 2))
            return start + 2
        if pair in _MISTAKES:
            raise GuardError(SYNTAX_ERROR, f"unexpected '{pair}'", start, _MISTAKES[pair], 2)
        char = self.text[start]
        if char in _ONE_CHAR_OPS:
            self.tokens.append(_Token("op", char, start, 1))
            return start + 1
        raise GuardError(SYNTAX_ERROR, f"unexpected character {char!r}", start,
                         _MISTAKES.get(char))


# ---------------------------------------------------------------------------------------------
# Parser

# Left binding powers; a higher power binds tighter. Comparisons do not chain.
_OR_BP, _AND_BP, _CMP_BP, _SUM_BP, _PROD_BP = 1, 2, 3, 4, 5
_INFIX_BP = {
    "or": _OR_BP,
    "and": _AND_BP,
    "<": _CMP_BP, "<=": _CMP_BP, ">": _CMP_BP, ">=": _CMP_BP, "==": _CMP_BP, "!=": _CMP_BP,
    "+": _SUM_BP, "-": _SUM_BP,
    "*": _PROD_BP, "/": _PROD_BP,
}
_ARITY = {"abs": (1, 1), "min": (2, None), "max": (2, None), "norm": (1, None)}


def _span(first: Any, last: Any) -> tuple[int, int]:
    return first.offset, last.offset + last.length - first.offset


class _Parser:
    def __init__(self, text: str, tokens: list[_Token]) -> None:
        self.text = text
        self.tokens = tokens
        self.index = 0
        self.nesting = 0
        # AST depth per node id; nodes stay referenced by the tree so ids are stable.
        self.depths: dict[int, int] = {}

    def peek(self) -> _Token:
        return self.tokens[self.index]

    def advance(self) -> _Token:
        token = self.tokens[self.index]
        if token.kind != "eof":
            self.index += 1
        return token

    def _infix(self, token: _Token) -> int:
        if token.kind in ("op", "kw"):
            return _INFIX_BP.get(token.text, 0)
        return 0

    def _made(self, node: Expr, *children: Expr) -> Expr:
        depth = 1 + max((self.depths.get(id(child), 1) for child in children), default=0)
        if depth > _MAX_DEPTH:
            raise GuardError(SYNTAX_ERROR, f"guard is too complex (more than {_MAX_DEPTH} "
                             "nested operations)", node.offset, "split it into simpler guards",
                             node.length)
        self.depths[id(node)] = depth
        return node

    def guard(self) -> Guard:
        expr = self.expr(0, None)
        hold: Expr | None = None
        token = self.peek()
        if token.kind == "kw" and token.text == "for":
            self.advance()
            hold = self.expr(_CMP_BP, token)
        end = self.peek()
        if end.kind != "eof":
            if hold is not None:
                raise GuardError(
                    SYNTAX_ERROR,
                    f"expected end of guard after the 'for' duration, found {end.describe()}",
                    end.offset,
                    "'for <duration>' must come last in a guard",
                    end.length,
                )
            expected = "an operator, 'for' or end of guard"
            raise GuardError(SYNTAX_ERROR, f"expected {expected}, found {end.describe()}",
                             end.offset, self._trailing_hint(end), end.length)
        return Guard(expr, hold, self.text)

    def _trailing_hint(self, token: _Token) -> str | None:
        if token.kind == "num":
            return "two values in a row need an operator between them"
        if token.kind == "name":
            return "two values in a row need an operator between them, e.g. 'and'"
        return None

    def expr(self, min_bp: int, after: _Token | None) -> Expr:
        self.nesting += 1
        if self.nesting > _MAX_NESTING:
            token = self.peek()
            raise GuardError(SYNTAX_ERROR, f"guard is nested too deeply (more than "
                             f"{_MAX_NESTING} levels)", token.offset, length=token.length)
        try:
            return self._expr(min_bp, after)
        finally:
            self.nesting -= 1

    def _expr(self, min_bp: int, after: _Token | None) -> Expr:
        left = self.prefix(min_bp, after)
        compared = False
        while True:
            token = self.peek()
            power = self._infix(token)
            if power <= min_bp:
                return left
            if power == _CMP_BP:
                if compared:
                    raise GuardError(
                        SYNTAX_ERROR,
                        f"comparisons cannot be chained: found '{token.text}' after a comparison",
                        token.offset,
                        "write 'a < b and b < c'",
                        token.length,
                    )
                compared = True
            self.advance()
            right = self.expr(power, token)
            offset, length = _span(left, right)
            node: Expr
            if power == _CMP_BP:
                node = Compare(token.text, left, right, token.offset, offset, length)
            elif power in (_OR_BP, _AND_BP):
                node = Logic(token.text, left, right, token.offset, offset, length)
            else:
                node = BinOp(token.text, left, right, token.offset, offset, length)
            left = self._made(node, left, right)

    def _expected_expression(self, token: _Token, after: _Token | None) -> GuardError:
        where = f" after '{after.text}'" if after is not None else ""
        hint = None
        if token.kind == "kw" and token.text == "for":
            hint = "'for <duration>' follows a complete condition, e.g. 'pose.z > 1 m for 2 s'"
        return GuardError(
            SYNTAX_ERROR,
            f"expected an expression{where}, found {token.describe()}",
            token.offset,
            hint,
            token.length,
        )

    def prefix(self, min_bp: int, after: _Token | None) -> Expr:
        token = self.advance()
        kind, text = token.kind, token.text
        if kind == "num":
            return self._made(Number(token.value, token.dim, token.has_unit, text, token.offset,
                                     token.length))
        if kind == "kw" and text in ("true", "false"):
            return self._made(Boolean(text == "true", token.offset, token.length))
        if kind == "param":
            return self._made(Param(text, token.offset, token.length))
        if kind == "name":
            if self.peek().kind == "op" and self.peek().text == "(":
                return self.call(token)
            return self._made(Name(text, token.offset, token.length))
        if kind == "op" and text == "(":
            inner = self.expr(0, token)
            close = self.advance()
            if close.kind != "op" or close.text != ")":
                is_for = close.kind == "kw" and close.text == "for"
                raise GuardError(
                    SYNTAX_ERROR,
                    f"this '(' is not closed (found {close.describe()} where ')' was expected)",
                    token.offset,
                    "'for' is only allowed at the end of the whole guard" if is_for
                    else "add the missing ')'",
                    token.length,
                )
            return inner
        if kind == "op" and text == "-":
            operand = self.expr(_PROD_BP, token)
            offset, length = _span(token, operand)
            return self._made(Neg(operand, offset, length), operand)
        if kind == "kw" and text == "not":
            if min_bp > _AND_BP:
                raise GuardError(
                    SYNTAX_ERROR,
                    f"'not' cannot appear directly after '{after.text if after else ''}'",
                    token.offset,
                    "put the 'not ...' part in parentheses",
                    token.length,
                )
            operand = self.expr(_AND_BP, token)
            offset, length = _span(token, operand)
            return self._made(Not(operand, offset, length), operand)
        if kind == "str":
            raise GuardError(
                SYNTAX_ERROR,
                "strings are only allowed as the argument of in_state()",
                token.offset,
                "signals and parameters are written without quotes",
                token.length,
            )
        raise self._expected_expression(token, after)

    def call(self, name: _Token) -> Expr:
        if name.text not in FUNCTIONS:
            raise GuardError(FORBIDDEN, f"function '{name.text}' is not allowed", name.offset,
                             _FUNCTION_HINT, name.length)
        opening = self.advance()
        if name.text == "in_state":
            return self._in_state(name, opening)
        args: list[Expr] = []
        close = self.peek()
        if close.kind == "op" and close.text == ")":
            self.advance()
        else:
            separator = opening
            while True:
                args.append(self.expr(0, separator))
                separator = self.advance()
                if separator.kind == "op" and separator.text == ")":
                    close = separator
                    break
                if separator.kind != "op" or separator.text != ",":
                    raise GuardError(
                        SYNTAX_ERROR,
                        f"expected ',' or ')' in the arguments of {name.text}(), "
                        f"found {separator.describe()}",
                        separator.offset,
                        length=separator.length,
                    )
        low, high = _ARITY[name.text]
        offset, length = _span(name, close)
        if len(args) < low or (high is not None and len(args) > high):
            wanted = (f"exactly {low} argument" if low == high else f"at least {low} arguments")
            raise GuardError(SYNTAX_ERROR, f"{name.text}() takes {wanted}, got {len(args)}",
                             offset, length=length)
        return self._made(Call(name.text, tuple(args), offset, length), *args)

    def _in_state(self, name: _Token, opening: _Token) -> Expr:
        argument = self.advance()
        if argument.kind not in ("name", "str") or (argument.kind == "str" and not argument.text):
            raise GuardError(
                SYNTAX_ERROR,
                f"expected a state name after 'in_state(', found {argument.describe()}",
                argument.offset,
                "write in_state(StateName) or in_state('State Name')",
                argument.length,
            )
        close = self.advance()
        if close.kind != "op" or close.text != ")":
            more = close.kind == "op" and close.text == ","
            raise GuardError(
                SYNTAX_ERROR,
                "in_state() takes exactly one state name" if more
                else f"expected ')' after the state name, found {close.describe()}",
                close.offset,
                length=close.length,
            )
        # Point at the state name: that is what an "unknown state" error is about.
        return self._made(InState(argument.text, argument.offset, argument.length))


@lru_cache(maxsize=4096)
def parse_guard(text: str) -> Guard:
    """Parse guard text into a :class:`Guard`; raises :class:`GuardError` on any problem."""
    if not isinstance(text, str):
        raise GuardError(SYNTAX_ERROR, f"a guard must be text, got {type(text).__name__}", 0)
    tokens = _Lexer(text).run()
    return _Parser(text, tokens).guard()


# ---------------------------------------------------------------------------------------------
# Checking and compiling


@dataclass(slots=True)
class GuardEnv:
    """What a guard reads at runtime.

    Any object with these two attributes works; this class is the simple ready-made one.
    ``signals`` values are SI, matching the declared units.
    """

    signals: Mapping[str, float | int | bool]
    active_states: Container[str] = frozenset()


Evaluator: TypeAlias = Callable[[GuardEnv], bool]


@dataclass(frozen=True, slots=True)
class CheckedGuard:
    """A guard ready to run: ``evaluate(env)`` tells whether its condition holds now.

    ``hold_s`` is the ``for`` duration in seconds (the runtime requires the condition to hold
    continuously that long), or None.
    """

    text: str
    hold_s: float | None
    signals_used: frozenset[str]
    states_used: frozenset[str]
    evaluate: Evaluator = field(repr=False, compare=False)


_Fn: TypeAlias = Callable[[Any], Any]


class _NoConst:
    __slots__ = ()


_NO_CONST = _NoConst()


def _never(env: Any) -> object:
    raise AssertionError("a guard with errors is never compiled")

_BOOL, _NUM, _ERR = "bool", "number", "error"


@dataclass(slots=True)
class _Typed:
    """Checker result for one node. ``flexible`` marks bare numbers adopting a dimension."""

    kind: str
    dim: Dim = DIMENSIONLESS
    flexible: bool = False
    fn: _Fn = _never
    const: object = _NO_CONST

    @property
    def is_const(self) -> bool:
        return self.const is not _NO_CONST


_ERROR = _Typed(_ERR)

_ARITH_FN: Mapping[str, Callable[[Any, Any], Any]] = MappingProxyType(
    {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv}
)
_COMPARE_FN: Mapping[str, Callable[[Any, Any], Any]] = MappingProxyType(
    {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
     "==": operator.eq, "!=": operator.ne}
)
_VERBS = {"+": "add", "-": "subtract", "*": "multiply", "/": "divide"}


# Closure factories. Each returns a function of the environment only; constants are bound at
# compile time so the hot path is plain attribute/index access and operator calls.


def _constant(value: object) -> _Fn:
    def run(env: Any) -> object:
        return value

    return run


def _read_signal(name: str) -> _Fn:
    if name == "t":
        return _read_time
    if name == "state.time_s":
        return _read_time_in_state

    def run(env: Any) -> object:
        try:
            return env.signals[name]
        except KeyError:
            raise SignalMissing(name) from None

    return run


def _read_time(env: Any) -> object:
    # The interpreter keeps the clock on the env, not in the signal table, so a tick does not
    # have to copy the adapter's signals; a plain env falls back to its table.
    try:
        return env.t
    except AttributeError:
        return env.signals["t"]


def _read_time_in_state(env: Any) -> object:
    try:
        return env.t - env.entered
    except AttributeError:
        return env.signals["state.time_s"]


def _binary(fn: Callable[[Any, Any], Any], left: _Typed, right: _Typed) -> _Fn:
    left_fn, right_fn = left.fn, right.fn
    if right.is_const:
        constant = right.const

        def run_right_const(env: Any) -> object:
            return fn(left_fn(env), constant)

        return run_right_const
    if left.is_const:
        constant = left.const

        def run_left_const(env: Any) -> object:
            return fn(constant, right_fn(env))

        return run_left_const

    def run(env: Any) -> object:
        return fn(left_fn(env), right_fn(env))

    return run


_CLOCK = frozenset({"t", "state.time_s"})  # read from the env, not the signal table
_FLIPPED = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}


def _compare_signal(name: str, op: str, constant: Any) -> _Fn:
    """``signals[name] OP constant`` as a single closure (written out per operator: calling
    operator.ge through a variable would cost another call per evaluation)."""
    if op == "<":
        def run(env: Any) -> object:
            try:
                return env.signals[name] < constant
            except KeyError:
                raise SignalMissing(name) from None
    elif op == "<=":
        def run(env: Any) -> object:
            try:
                return env.signals[name] <= constant
            except KeyError:
                raise SignalMissing(name) from None
    elif op == ">":
        def run(env: Any) -> object:
            try:
                return env.signals[name] > constant
            except KeyError:
                raise SignalMissing(name) from None
    elif op == ">=":
        def run(env: Any) -> object:
            try:
                return env.signals[name] >= constant
            except KeyError:
                raise SignalMissing(name) from None
    elif op == "==":
        def run(env: Any) -> object:
            try:
                return env.signals[name] == constant
            except KeyError:
                raise SignalMissing(name) from None
    else:
        def run(env: Any) -> object:
            try:
                return env.signals[name] != constant
            except KeyError:
                raise SignalMissing(name) from None
    return run


def _and(left: _Fn, right: _Fn) -> _Fn:
    def run(env: Any) -> object:
        return left(env) and right(env)

    return run


def _or(left: _Fn, right: _Fn) -> _Fn:
    def run(env: Any) -> object:
        return left(env) or right(env)

    return run


def _not(operand: _Fn) -> _Fn:
    def run(env: Any) -> object:
        return not operand(env)

    return run


def _negate(operand: _Fn) -> _Fn:
    def run(env: Any) -> object:
        return -operand(env)

    return run


def _call(fn: Callable[..., Any], args: list[_Fn]) -> _Fn:
    if len(args) == 1:
        (only,) = args

        def run_one(env: Any) -> object:
            return fn(only(env))

        return run_one
    if len(args) == 2:
        first, second = args

        def run_two(env: Any) -> object:
            return fn(first(env), second(env))

        return run_two
    frozen_args = tuple(args)

    def run(env: Any) -> object:
        return fn(*[arg(env) for arg in frozen_args])

    return run


def _in_state(state: str) -> _Fn:
    def run(env: Any) -> object:
        return state in env.active_states

    return run


def _top(root: _Fn, text: str) -> Evaluator:
    def evaluate(env: GuardEnv) -> bool:
        try:
            return bool(root(env))
        except ZeroDivisionError:
            raise GuardRuntimeError(f"division by zero in guard '{text}'") from None
        except (TypeError, ArithmeticError) as error:
            # A publisher sent a value of the wrong type (None, a string...) or one too large.
            raise GuardRuntimeError(f"cannot evaluate guard '{text}': {error}") from error

    return evaluate


_FUNCTION_IMPL: Mapping[str, Callable[..., Any]] = MappingProxyType(
    {"abs": abs, "min": min, "max": max, "norm": math.hypot}
)


def _did_you_mean(candidates: list[str], prefix: str = "") -> str | None:
    if not candidates:
        return None
    quoted = [f"'{prefix}{name}'" for name in candidates]
    if len(quoted) == 1:
        return f"did you mean {quoted[0]}?"
    return f"did you mean {', '.join(quoted[:-1])} or {quoted[-1]}?"


class _Checker:
    def __init__(
        self,
        signals: SignalCatalogue,
        params: Mapping[str, Quantity | bool | float],
        resolve_state: Callable[[str], str | None] | None,
    ) -> None:
        self.signals = signals
        self.params = params
        self.resolve_state = resolve_state
        self.errors: list[GuardError] = []
        self.signals_used: set[str] = set()
        self.states_used: set[str] = set()

    def error(self, code: str, message: str, node: Any, hint: str | None = None, *,
              offset: int | None = None, length: int | None = None) -> _Typed:
        self.errors.append(GuardError(
            code, message, node.offset if offset is None else offset, hint,
            node.length if length is None else length,
        ))
        return _ERROR

    @staticmethod
    def what(typed: _Typed) -> str:
        if typed.kind == _BOOL:
            return "a boolean (true/false)"
        if typed.flexible:
            return "a number"
        return describe(typed.dim, article=True, unit=True)

    def check(self, node: Expr) -> _Typed:
        match node:
            case Number():
                return _Typed(_NUM, node.dim, not node.has_unit, _constant(node.value),
                              node.value)
            case Boolean():
                return _Typed(_BOOL, fn=_constant(node.value), const=node.value)
            case Param():
                return self.param(node)
            case Name():
                return self.name(node)
            case Neg():
                return self.negate(node)
            case Not():
                return self.logical_not(node)
            case BinOp():
                return self.arithmetic(node)
            case Compare():
                return self.compare(node)
            case Logic():
                return self.logic(node)
            case Call():
                return self.call(node)
            case InState():
                return self.in_state(node)
        raise TypeError(f"not a guard expression node: {node!r}")

    def param(self, node: Param) -> _Typed:
        if node.name not in self.params:
            hint = _did_you_mean(
                difflib.get_close_matches(node.name, list(self.params), n=3, cutoff=0.6), "$"
            )
            if node.name in self.signals:
                hint = f"'{node.name}' is a signal; write it without '$'"
            return self.error(UNKNOWN_PARAM, f"unknown parameter '${node.name}'", node, hint)
        value = self.params[node.name]
        if isinstance(value, bool):
            return _Typed(_BOOL, fn=_constant(value), const=value)
        if isinstance(value, Quantity):
            number, dim = value.value, value.dim
        elif isinstance(value, int | float):
            number, dim = float(value), DIMENSIONLESS
        else:
            return self.error(TYPE_ERROR, f"parameter '${node.name}' is "
                              f"{type(value).__name__}, not a number or boolean", node)
        if not math.isfinite(number):
            return self.error(TYPE_ERROR, f"parameter '${node.name}' is not a finite number",
                              node)
        # A parameter given as a bare number carries no unit, so it adapts like a literal.
        return _Typed(_NUM, dim, dim.is_dimensionless(), _constant(number), number)

    def name(self, node: Name) -> _Typed:
        spec = self.signals.get(node.name)
        if spec is None:
            hint = _did_you_mean(self.signals.suggest(node.name))
            if node.name in self.params:
                hint = f"did you mean the parameter '${node.name}'?"
            elif node.name in ("True", "False"):
                hint = f"booleans are written in lower case: '{node.name.lower()}'"
            elif node.name in FUNCTIONS:
                hint = f"{node.name}() is a function; call it with parentheses"
            return self.error(UNKNOWN_SIGNAL, f"unknown signal '{node.name}'", node, hint)
        self.signals_used.add(spec.name)
        fn = _read_signal(spec.name)
        if spec.type is SignalType.BOOL:
            return _Typed(_BOOL, fn=fn)
        if spec.type is SignalType.RECORDS:
            return self.error(TYPE_ERROR, f"'{node.name}' holds records (structured sensor data) "
                              "that a guard cannot compare", node,
                              "a behavior reads it; a guard can use a scalar signal such as "
                              "'camera.markers_visible'")
        return _Typed(_NUM, spec.dim, False, fn)

    def negate(self, node: Neg) -> _Typed:
        operand = self.check(node.operand)
        if operand.kind == _ERR:
            return _ERROR
        if operand.kind == _BOOL:
            return self.error(TYPE_ERROR, "'-' needs a number; got a boolean (true/false)",
                              node.operand, "use 'not' to negate a condition")
        if operand.is_const:
            value = -cast(float, operand.const)
            return _Typed(_NUM, operand.dim, operand.flexible, _constant(value), value)
        return _Typed(_NUM, operand.dim, operand.flexible, _negate(operand.fn))

    def logical_not(self, node: Not) -> _Typed:
        operand = self.check(node.operand)
        if operand.kind == _ERR:
            return _ERROR
        if operand.kind != _BOOL:
            return self.error(TYPE_ERROR, f"'not' needs true or false; got {self.what(operand)}",
                              node.operand, "compare it first, e.g. 'not pose.z > 1 m'")
        if operand.is_const:
            return _Typed(_BOOL, fn=_constant(not operand.const), const=not operand.const)
        return _Typed(_BOOL, fn=_not(operand.fn))

    @staticmethod
    def _unify(items: list[_Typed]) -> tuple[Dim, bool, tuple[_Typed, _Typed] | None]:
        """(common dimension, all flexible, first clashing pair or None) of numeric operands."""
        fixed = [item for item in items if not item.flexible]
        if not fixed:
            return DIMENSIONLESS, True, None
        for item in fixed[1:]:
            if item.dim != fixed[0].dim:
                return fixed[0].dim, False, (fixed[0], item)
        return fixed[0].dim, False, None

    @staticmethod
    def _fold(fn: Callable[..., Any], *values: object) -> object:
        try:
            return fn(*values)
        except (ArithmeticError, ValueError):
            # Leave the failure to runtime (where it becomes a GuardRuntimeError).
            return _NO_CONST

    def _unit_hint(self, node: BinOp | Compare, left: _Typed, right: _Typed) -> str | None:
        for literal, other in ((node.right, left), (node.left, right)):
            if isinstance(literal, Number) and literal.has_unit and not other.flexible:
                return f"write the value in {other.dim} ({describe(other.dim)})"
        for param, mine, other in ((node.right, right, left), (node.left, left, right)):
            if isinstance(param, Param) and not mine.flexible and not other.flexible:
                return (f"'${param.name}' is {describe(mine.dim, article=True, unit=True)}; "
                        f"compare it with {describe(mine.dim, article=True)}")
        return None

    def arithmetic(self, node: BinOp) -> _Typed:
        left, right = self.check(node.left), self.check(node.right)
        if left.kind == _ERR or right.kind == _ERR:
            return _ERROR
        bad = False
        for side, typed in ((node.left, left), (node.right, right)):
            if typed.kind == _BOOL:
                self.error(TYPE_ERROR, f"cannot {_VERBS[node.op]} booleans (true/false)", side)
                bad = True
        if bad:
            return _ERROR
        if node.op in ("+", "-"):
            dim, flexible, clash = self._unify([left, right])
            if clash is not None:
                message = (f"cannot add {self.what(left)} and {self.what(right)}"
                           if node.op == "+" else
                           f"cannot subtract {self.what(right)} from {self.what(left)}")
                return self.error(DIMENSION_MISMATCH, message, node,
                                  self._unit_hint(node, left, right), offset=node.op_offset,
                                  length=1)
        else:
            dim = left.dim * right.dim if node.op == "*" else left.dim / right.dim
            flexible = left.flexible and right.flexible
            if node.op == "/" and right.is_const and right.const == 0:
                return self.error(TYPE_ERROR, "division by zero", node, offset=node.op_offset,
                                  length=1)
        fn = _ARITH_FN[node.op]
        if left.is_const and right.is_const:
            value = self._fold(fn, left.const, right.const)
            if value is not _NO_CONST:
                return _Typed(_NUM, dim, flexible, _constant(value), value)
        return _Typed(_NUM, dim, flexible, _binary(fn, left, right))

    def compare(self, node: Compare) -> _Typed:
        left, right = self.check(node.left), self.check(node.right)
        if left.kind == _ERR or right.kind == _ERR:
            return _ERROR
        if left.kind != right.kind:
            return self.error(
                TYPE_ERROR, f"cannot compare {self.what(left)} with {self.what(right)}", node,
                "compare a boolean signal with true/false, or a number with a number",
                offset=node.op_offset, length=len(node.op),
            )
        if left.kind == _BOOL and node.op not in ("==", "!="):
            return self.error(TYPE_ERROR, f"'{node.op}' needs numbers; got booleans", node,
                              "only '==' and '!=' compare true/false values",
                              offset=node.op_offset, length=len(node.op))
        if left.kind == _NUM and self._unify([left, right])[2] is not None:
            return self.error(
                DIMENSION_MISMATCH,
                f"cannot compare {self.what(left)} with {self.what(right)}",
                node, self._unit_hint(node, left, right), offset=node.op_offset,
                length=len(node.op),
            )
        fn = _COMPARE_FN[node.op]
        if left.is_const and right.is_const:
            value = bool(fn(left.const, right.const))
            return _Typed(_BOOL, fn=_constant(value), const=value)
        # The commonest guard, 'signal OP constant', gets one closure instead of three.
        if isinstance(node.left, Name) and right.is_const and node.left.name not in _CLOCK:
            return _Typed(_BOOL, fn=_compare_signal(node.left.name, node.op, right.const))
        if isinstance(node.right, Name) and left.is_const and node.right.name not in _CLOCK:
            return _Typed(_BOOL, fn=_compare_signal(node.right.name, _FLIPPED[node.op],
                                                    left.const))
        return _Typed(_BOOL, fn=_binary(fn, left, right))

    def logic(self, node: Logic) -> _Typed:
        left, right = self.check(node.left), self.check(node.right)
        bad = left.kind == _ERR or right.kind == _ERR
        for side, typed in ((node.left, left), (node.right, right)):
            if typed.kind == _NUM:
                self.error(TYPE_ERROR, f"'{node.op}' needs true or false on both sides; got "
                           f"{self.what(typed)}", side, "compare it, e.g. 'pose.z > 1 m'")
                bad = True
        if bad:
            return _ERROR
        if left.is_const and right.is_const:
            value = (bool(left.const and right.const) if node.op == "and"
                     else bool(left.const or right.const))
            return _Typed(_BOOL, fn=_constant(value), const=value)
        combine = _and if node.op == "and" else _or
        return _Typed(_BOOL, fn=combine(left.fn, right.fn))

    def call(self, node: Call) -> _Typed:
        args = [self.check(arg) for arg in node.args]
        bad = any(arg.kind == _ERR for arg in args)
        for arg_node, typed in zip(node.args, args, strict=True):
            if typed.kind == _BOOL:
                self.error(TYPE_ERROR, f"{node.func}() needs numbers; got a boolean (true/false)",
                           arg_node)
                bad = True
        if bad:
            return _ERROR
        dim, flexible, clash = self._unify(args)
        if clash is not None:
            culprit = next(n for n, t in zip(node.args, args, strict=True) if t is clash[1])
            return self.error(
                DIMENSION_MISMATCH,
                f"the arguments of {node.func}() must have one dimension; got "
                f"{self.what(clash[0])} and {self.what(clash[1])}",
                culprit,
            )
        impl = _FUNCTION_IMPL[node.func]
        if all(arg.is_const for arg in args):
            value = self._fold(impl, *(arg.const for arg in args))
            if value is not _NO_CONST:
                return _Typed(_NUM, dim, flexible, _constant(value), value)
        return _Typed(_NUM, dim, flexible, _call(impl, [arg.fn for arg in args]))

    def in_state(self, node: InState) -> _Typed:
        qualified = self.resolve_state(node.state) if self.resolve_state else None
        if qualified is None:
            return self.error(
                UNKNOWN_STATE, f"unknown state '{node.state}' in in_state()", node,
                "in_state() takes the name of a state of this mission; check its spelling "
                "and, for a nested state, its qualified name",
            )
        self.states_used.add(qualified)
        return _Typed(_BOOL, fn=_in_state(qualified))

    def hold(self, node: Expr) -> float | None:
        typed = self.check(node)
        if typed.kind == _ERR:
            return None
        need = "the 'for' duration must be a duration like '2 s' or a $parameter"
        if typed.kind == _BOOL:
            self.error(TYPE_ERROR, f"{need}; got a boolean (true/false)", node)
            return None
        if not typed.is_const:
            self.error(TYPE_ERROR, f"{need}; it cannot depend on signals", node)
            return None
        if not typed.flexible and typed.dim != TIME:
            self.error(TYPE_ERROR, f"{need}; got {self.what(typed)}", node,
                       "write it in s, ms or min")
            return None
        seconds = float(cast(float, typed.const))
        if not seconds > 0:
            self.error(TYPE_ERROR,
                       f"the 'for' duration must be longer than zero; got {seconds:g} s", node,
                       "use a positive duration, or drop 'for' to react at once")
            return None
        return seconds


def check_guard(
    guard: Guard | str,
    *,
    signals: SignalCatalogue,
    params: Mapping[str, Quantity | bool | float] | None = None,
    resolve_state: Callable[[str], str | None] | None = None,
) -> tuple[CheckedGuard | None, list[GuardError]]:
    """Resolve, type-check and compile a guard, collecting every problem found.

    Bare number literals (and parameters given as bare numbers or dimensionless Quantities)
    adopt the dimension of the other operand in ``+``, ``-``, comparisons and min/max/norm; a
    bare ``for`` duration is taken as seconds. ``resolve_state`` maps a state name as written
    to its qualified name, or None when there is no such state; without it every in_state()
    is an unknown state. Returns ``(CheckedGuard, [])`` or ``(None, errors)`` with errors in
    text order. Text is parsed first, a parse error being the only error then.
    """
    if isinstance(guard, str):
        try:
            guard = parse_guard(guard)
        except GuardError as error:
            return None, [error]
    checker = _Checker(signals, params if params is not None else {}, resolve_state)
    typed = checker.check(guard.expr)
    if typed.kind == _NUM:
        checker.error(TYPE_ERROR, f"a guard must be true or false; got {checker.what(typed)}",
                      guard.expr, "compare it with something, e.g. 'pose.z > 1.5 m'")
    hold_s = checker.hold(guard.hold) if guard.hold is not None else None
    errors = sorted(checker.errors, key=lambda error: error.offset)
    if errors:
        return None, errors
    return (
        CheckedGuard(
            text=guard.text,
            hold_s=hold_s,
            signals_used=frozenset(checker.signals_used),
            states_used=frozenset(checker.states_used),
            evaluate=_top(typed.fn, guard.text),
        ),
        [],
    )


@dataclass(frozen=True, slots=True)
class CheckedValue:
    """A value expression ready to run (the ``set`` action's ``var.n + 1``): ``evaluate(env)``
    gives its value now; ``is_bool`` tells a condition from a number, ``dim`` is the number's
    dimension (None when it is a bare number that takes any)."""

    text: str
    is_bool: bool
    dim: Dim | None
    signals_used: frozenset[str]
    evaluate: Callable[[Any], Any] = field(repr=False, compare=False)


def check_value(
    text: str,
    *,
    signals: SignalCatalogue,
    params: Mapping[str, Quantity | bool | float] | None = None,
) -> tuple[CheckedValue | None, list[GuardError]]:
    """Parse, type-check and compile an expression in the guard language that gives a value
    (a number with a unit, or true/false) instead of a condition; no ``for``."""
    try:
        parsed = parse_guard(text)
    except GuardError as error:
        return None, [error]
    checker = _Checker(signals, params if params is not None else {}, None)
    if parsed.hold is not None:
        checker.error(FORBIDDEN, "a value has no 'for' duration", parsed.hold,
                      "write the expression alone, e.g. 'var.count + 1'")
    typed = checker.check(parsed.expr)
    errors = sorted(checker.errors, key=lambda error: error.offset)
    if errors:
        return None, errors
    root = typed.fn

    def evaluate(env: Any) -> Any:
        try:
            return root(env)
        except ZeroDivisionError:
            raise GuardRuntimeError(f"division by zero in '{text}'") from None
        except (TypeError, ArithmeticError) as error:
            raise GuardRuntimeError(f"cannot evaluate '{text}': {error}") from error

    return CheckedValue(text, typed.kind == _BOOL, None if typed.flexible else typed.dim,
                        frozenset(checker.signals_used), evaluate), []
