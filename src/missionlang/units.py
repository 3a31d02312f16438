"""Physical units and quantities for missionlang.

This module owns the unit vocabulary of the mission language: the :class:`Dim` exponent vector,
SI :class:`Quantity` values, parsing of unit strings (``"m/s^2"``) and quantity strings
(``"500 ms"``), and the conversion rule the compiler applies to YAML values (a bare number is
already SI in the expected dimension; a string must carry the expected dimension).

It is the bottom of the pipeline: it uses the standard library only and must not import yaml,
jsonschema, numpy, or any later missionlang stage (signals, guards, loader, schema, compiler).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from types import MappingProxyType

__all__ = [
    "ACCELERATION",
    "ANGLE",
    "ANGULAR_ACCELERATION",
    "ANGULAR_VELOCITY",
    "AREA",
    "CURRENT",
    "DIMENSIONLESS",
    "DIM_BY_NAME",
    "FORCE",
    "FREQUENCY",
    "LENGTH",
    "MASS",
    "PERCENT",
    "POWER",
    "STIFFNESS",
    "TIME",
    "TORQUE",
    "VELOCITY",
    "VOLTAGE",
    "Dim",
    "Quantity",
    "UnitError",
    "convert",
    "describe",
    "known_units",
    "parse_quantity",
    "parse_unit",
]


class UnitError(ValueError):
    """A unit or quantity could not be understood.

    ``offset`` is the 0-based position of the offending part inside the text that was parsed,
    when one part is to blame; callers embedding the text elsewhere (guards) shift it.
    """

    def __init__(self, message: str, hint: str | None = None, *, offset: int | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.offset = offset

    def __str__(self) -> str:
        if self.hint:
            return f"{self.message} ({self.hint})"
        return self.message


_BASES = ("kg", "m", "s", "A", "rad", "pct")


@dataclass(frozen=True, slots=True)
class Dim:
    """A dimension as integer exponents of the base units.

    ``rad`` and ``pct`` are kept as dimensions of their own although SI treats them as
    dimensionless: that is what lets the checker refuse ``pose.yaw < 2 m`` or
    ``battery.percent < 3 V`` instead of silently comparing numbers.
    """

    m: int = 0
    kg: int = 0
    s: int = 0
    A: int = 0
    rad: int = 0
    pct: int = 0

    def _exponents(self) -> tuple[int, ...]:
        return (self.m, self.kg, self.s, self.A, self.rad, self.pct)

    def __mul__(self, other: Dim) -> Dim:
        if not isinstance(other, Dim):
            return NotImplemented
        return Dim(*(a + b for a, b in zip(self._exponents(), other._exponents(), strict=True)))

    def __truediv__(self, other: Dim) -> Dim:
        if not isinstance(other, Dim):
            return NotImplemented
        return Dim(*(a - b for a, b in zip(self._exponents(), other._exponents(), strict=True)))

    def __pow__(self, exponent: int) -> Dim:
        # bool is an int subclass, but Dim ** True is certainly a bug at the call site.
        if not isinstance(exponent, int) or isinstance(exponent, bool):
            return NotImplemented
        return Dim(*(a * exponent for a in self._exponents()))

    def is_dimensionless(self) -> bool:
        """True when every exponent is zero."""
        return not any(self._exponents())

    def __str__(self) -> str:
        return _format_dim(self)

    def __repr__(self) -> str:
        parts = [f"{name}={value}" for name, value in _named_exponents(self) if value]
        return f"Dim({', '.join(parts)})"


def _named_exponents(dim: Dim) -> list[tuple[str, int]]:
    return [(name, getattr(dim, name)) for name in _BASES]


DIMENSIONLESS = Dim()
LENGTH = Dim(m=1)
MASS = Dim(kg=1)
TIME = Dim(s=1)
CURRENT = Dim(A=1)
ANGLE = Dim(rad=1)
PERCENT = Dim(pct=1)
AREA = LENGTH**2
FREQUENCY = TIME**-1
VELOCITY = LENGTH / TIME
ACCELERATION = VELOCITY / TIME
ANGULAR_VELOCITY = ANGLE / TIME
ANGULAR_ACCELERATION = ANGULAR_VELOCITY / TIME
FORCE = MASS * ACCELERATION
TORQUE = FORCE * LENGTH
STIFFNESS = FORCE / LENGTH
POWER = TORQUE / TIME
VOLTAGE = POWER / CURRENT

DIM_BY_NAME: Mapping[str, Dim] = MappingProxyType(
    {
        "dimensionless": DIMENSIONLESS,
        "duration": TIME,
        "length": LENGTH,
        "angle": ANGLE,
        "frequency": FREQUENCY,
        "force": FORCE,
        "speed": VELOCITY,
        "acceleration": ACCELERATION,
        "angular_speed": ANGULAR_VELOCITY,
        "mass": MASS,
        "voltage": VOLTAGE,
        "percent": PERCENT,
        "current": CURRENT,
        "power": POWER,
        "torque": TORQUE,
    }
)

_DESCRIPTIONS: Mapping[Dim, str] = MappingProxyType(
    {
        DIMENSIONLESS: "dimensionless number",
        TIME: "duration",
        LENGTH: "length",
        ANGLE: "angle",
        FREQUENCY: "frequency",
        FORCE: "force",
        VELOCITY: "speed",
        ACCELERATION: "acceleration",
        ANGULAR_VELOCITY: "angular speed",
        ANGULAR_ACCELERATION: "angular acceleration",
        MASS: "mass",
        VOLTAGE: "voltage",
        PERCENT: "percentage",
        CURRENT: "current",
        POWER: "power",
        TORQUE: "torque",
        STIFFNESS: "stiffness",
        AREA: "area",
    }
)

# Whole-dimension spellings tried before the generic factor list, so the common derived
# quantities read the way an engineer would write them.
_NAMED_DIMS: Mapping[Dim, str] = MappingProxyType(
    {
        DIMENSIONLESS: "1",
        FREQUENCY: "Hz",
        FORCE: "N",
        VOLTAGE: "V",
        POWER: "W",
        TORQUE: "N*m",
        STIFFNESS: "N/m",
    }
)

# Derived units that may be factored out of other dimensions ("N/m^2", "V/m", "W/s"); on a
# tie the earlier one wins, so a torque per angle reads "N*m/rad" rather than "W*s/rad".
_FACTORABLE = (("N", FORCE), ("W", POWER), ("V", VOLTAGE))

_SYMBOL = {"kg": "kg", "m": "m", "s": "s", "A": "A", "rad": "rad", "pct": "%"}


def _power_text(symbol: str, exponent: int) -> str:
    return symbol if exponent == 1 else f"{symbol}^{exponent}"


def _join_factors(numerator: list[str], denominator: list[str]) -> str:
    top = "*".join(numerator) if numerator else "1"
    if not denominator:
        return top
    bottom = denominator[0] if len(denominator) == 1 else f"({'*'.join(denominator)})"
    return f"{top}/{bottom}"


def _generic_factors(dim: Dim) -> tuple[list[str], list[str]]:
    numerator: list[str] = []
    denominator: list[str] = []
    for name, exponent in _named_exponents(dim):
        if exponent > 0:
            numerator.append(_power_text(_SYMBOL[name], exponent))
        elif exponent < 0:
            denominator.append(_power_text(_SYMBOL[name], -exponent))
    return numerator, denominator


def _complexity(dim: Dim) -> int:
    return sum(abs(exponent) for exponent in dim._exponents())


def _format_dim(dim: Dim) -> str:
    named = _NAMED_DIMS.get(dim)
    if named is not None:
        return named
    best: tuple[str, Dim] | None = None
    for symbol, derived in _FACTORABLE:
        rest = dim / derived
        if rest.kg or rest.A:
            continue
        if _complexity(rest) < (_complexity(best[1]) if best else _complexity(dim)):
            best = (symbol, rest)
    if best is None:
        return _join_factors(*_generic_factors(dim))
    numerator, denominator = _generic_factors(best[1])
    return _join_factors([best[0], *numerator], denominator)


def describe(dim: Dim, *, article: bool = False, unit: bool = False) -> str:
    """Name a dimension for messages: ``describe(TIME) == "duration"``.

    With ``article`` the name gets "a"/"an"; with ``unit`` the SI unit follows in parentheses,
    giving phrases like "a length (m)" for "expected a duration (s), got a length (m)".
    Dimensions without a name are described by their unit ("quantity in kg/m^3").
    """
    name = _DESCRIPTIONS.get(dim)
    known = name is not None
    if name is None:
        name = f"quantity in {dim}"
    if unit and known and not dim.is_dimensionless():
        name = f"{name} ({dim})"
    if article:
        name = f"{'an' if name[0] in 'aeiou' else 'a'} {name}"
    return name


# Scales are exact fractions so that "5 cm" is 5/100 rounded once, i.e. exactly 0.05, and
# "90 deg" is exactly math.pi / 2; chained float multiplications would drift in the last bit.
_UNITS: Mapping[str, tuple[Fraction, Dim]] = MappingProxyType(
    {
        "m": (Fraction(1), LENGTH),
        "cm": (Fraction(1, 100), LENGTH),
        "mm": (Fraction(1, 1000), LENGTH),
        "km": (Fraction(1000), LENGTH),
        "kg": (Fraction(1), MASS),
        "g": (Fraction(1, 1000), MASS),
        "s": (Fraction(1), TIME),
        "ms": (Fraction(1, 1000), TIME),
        "us": (Fraction(1, 1_000_000), TIME),
        "µs": (Fraction(1, 1_000_000), TIME),
        "μs": (Fraction(1, 1_000_000), TIME),
        "min": (Fraction(60), TIME),
        "h": (Fraction(3600), TIME),
        "rad": (Fraction(1), ANGLE),
        "deg": (Fraction(math.pi) / 180, ANGLE),
        "Hz": (Fraction(1), FREQUENCY),
        "kHz": (Fraction(1000), FREQUENCY),
        "N": (Fraction(1), FORCE),
        "V": (Fraction(1), VOLTAGE),
        "mV": (Fraction(1, 1000), VOLTAGE),
        "A": (Fraction(1), CURRENT),
        "mA": (Fraction(1, 1000), CURRENT),
        "W": (Fraction(1), POWER),
        "%": (Fraction(1), PERCENT),
        "1": (Fraction(1), DIMENSIONLESS),
    }
)

# Spelled-out names people type from habit; the hint then names the symbol to use instead.
_LONG_NAMES: Mapping[str, str] = MappingProxyType(
    {
        "meter": "m",
        "meters": "m",
        "metre": "m",
        "metres": "m",
        "gram": "g",
        "grams": "g",
        "sec": "s",
        "secs": "s",
        "second": "s",
        "seconds": "s",
        "msec": "ms",
        "millisecond": "ms",
        "milliseconds": "ms",
        "minute": "min",
        "minutes": "min",
        "mins": "min",
        "hour": "h",
        "hours": "h",
        "hr": "h",
        "degree": "deg",
        "degrees": "deg",
        "degs": "deg",
        "radian": "rad",
        "radians": "rad",
        "hertz": "Hz",
        "newton": "N",
        "newtons": "N",
        "volt": "V",
        "volts": "V",
        "amp": "A",
        "amps": "A",
        "ampere": "A",
        "watt": "W",
        "watts": "W",
        "percent": "%",
        "pct": "%",
        "kph": "km/h",
        "mps": "m/s",
    }
)

_SUPERSCRIPTS = {"²": 2, "³": 3}
_FACTOR_RE = re.compile(r"(?P<name>[^\^²³]*)(?:\^(?P<exp>[+-]?[0-9]+)|(?P<sup>[²³]))?")
# The middle dot and the dot operator look alike in rendered docs; accept both for '*'.
_MULTIPLY = "*·⋅"


def known_units() -> list[str]:
    """The unit symbols parse_unit accepts as factors, in table order."""
    return list(_UNITS)


def _unknown_unit_hint(name: str) -> str:
    if name in _LONG_NAMES:
        return f"write '{_LONG_NAMES[name]}'"
    lowered = name.lower()
    if lowered in _LONG_NAMES:
        return f"write '{_LONG_NAMES[lowered]}'"
    same_case = [unit for unit in _UNITS if unit.lower() == lowered]
    if same_case:
        return f"units are case-sensitive: did you mean '{same_case[0]}'?"
    digits = re.fullmatch(r"([^\W\d_]+|%)([0-9]+)", name)
    if digits and digits.group(1) in _UNITS:
        return f"write exponents with '^': '{digits.group(1)}^{digits.group(2)}'"
    close = difflib.get_close_matches(name, list(_UNITS), n=3, cutoff=0.6)
    if close:
        return "did you mean " + " or ".join(f"'{unit}'" for unit in close) + "?"
    return "known units: " + ", ".join(unit for unit in _UNITS if unit not in ("µs", "μs"))


def _parse_factor(text: str, start: int) -> tuple[Fraction, Dim]:
    stripped = text.strip()
    # Point errors at the factor itself rather than at the whitespace around it.
    at = start + (len(text) - len(text.lstrip()))
    if not stripped:
        raise UnitError("missing unit before or after an operator", offset=at)
    match = _FACTOR_RE.fullmatch(stripped)
    name = match.group("name") if match else stripped
    if match is None or not name:
        raise UnitError(f"malformed unit factor '{stripped}'",
                        "write exponents as whole numbers, e.g. 'm^2' or 's^-1'", offset=at)
    if name not in _UNITS:
        raise UnitError(f"unknown unit '{name}'", _unknown_unit_hint(name), offset=at)
    scale, dim = _UNITS[name]
    exponent_text = match.group("exp")
    if exponent_text is not None:
        # Bounded before int(): no physical unit needs large powers, and it keeps the exact
        # Fraction scales small (and int() away from its 4300-digit limit).
        if len(exponent_text.lstrip("+-")) > 2 or abs(int(exponent_text)) > 12:
            raise UnitError(f"the exponent of '{name}' is too large", "use at most ^12",
                            offset=at)
        exponent = int(exponent_text)
    elif match.group("sup") is not None:
        exponent = _SUPERSCRIPTS[match.group("sup")]
    else:
        exponent = 1
    return scale**exponent, dim**exponent


def _parse_product(text: str, start: int) -> tuple[Fraction, Dim]:
    scale = Fraction(1)
    dim = DIMENSIONLESS
    position = 0
    for piece in re.split(f"[{_MULTIPLY}]", text):
        factor_scale, factor_dim = _parse_factor(piece, start + position)
        scale *= factor_scale
        dim = dim * factor_dim
        position += len(piece) + 1
    return scale, dim


@lru_cache(maxsize=1024)
def _parse_unit_exact(text: str) -> tuple[Fraction, Dim]:
    if not isinstance(text, str):
        raise UnitError(f"a unit must be a string, got {type(text).__name__}")
    if not text.strip():
        return Fraction(1), DIMENSIONLESS
    if text.count("/") > 1:
        second = text.index("/", text.index("/") + 1)
        raise UnitError(f"unit '{text.strip()}' has more than one '/'",
                        "put every denominator factor after a single '/', e.g. 'kg/m*s^2'",
                        offset=second)
    top, slash, bottom = text.partition("/")
    scale, dim = _parse_product(top, 0)
    if slash:
        bottom_start = len(top) + 1
        inner = bottom.strip()
        # A parenthesised denominator is accepted because str(Dim) writes "kg/(m*s^2)".
        if inner.startswith("(") and inner.endswith(")"):
            lead = len(bottom) - len(bottom.lstrip()) + 1
            bottom_start += lead
            bottom = inner[1:-1]
        bottom_scale, bottom_dim = _parse_product(bottom, bottom_start)
        scale /= bottom_scale
        dim = dim / bottom_dim
    return scale, dim


def parse_unit(text: str) -> tuple[float, Dim]:
    """Parse a unit string into (scale to SI, dimension).

    ``parse_unit("km/h") == (1000 / 3600, VELOCITY)``. Factors are joined by ``*`` or ``·``,
    at most one ``/`` separates numerator and denominator (everything after it divides), and
    factors take exponents ``^2``, ``^-1``, ``²`` or ``³``. An empty string or ``"1"`` is
    dimensionless with scale 1. Raises :class:`UnitError` with a did-you-mean hint.
    """
    if not isinstance(text, str):  # a mapping or list from a file: no unit, and unhashable
        raise UnitError(f"a unit is text such as 'm' or 'm/s', got {_kind_of(text)}",
                        hint="write the unit as text, e.g. unit: m")
    scale, dim = _parse_unit_exact(text)
    return float(scale), dim


def _kind_of(value: object) -> str:
    return {dict: "a mapping", list: "a list", bool: "true or false"}.get(
        type(value), type(value).__name__)


def _to_si(value: float, scale: Fraction) -> float:
    if scale == 1:
        return value
    try:
        result = float(Fraction(value) * scale)
    except OverflowError:
        result = math.inf
    if not math.isfinite(result):
        raise UnitError(f"{value!r} is too large once converted to SI units")
    return result


@dataclass(frozen=True, slots=True)
class Quantity:
    """A value in SI base units together with its dimension."""

    value: float
    dim: Dim

    @classmethod
    def of(cls, value: float, unit: str) -> Quantity:
        """Build a quantity from a value in ``unit``: ``Quantity.of(5, "cm").value == 0.05``."""
        number = _finite_number(value)
        scale, dim = _parse_unit_exact(unit)
        return cls(_to_si(number, scale), dim)

    def __str__(self) -> str:
        if self.dim.is_dimensionless():
            return f"{self.value:g}"
        return f"{self.value:g} {self.dim}"


_NUMBER_RE = re.compile(
    r"\s*(?P<number>[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*(?P<unit>.*?)\s*",
    re.DOTALL,
)
_NON_FINITE_RE = re.compile(r"\s*[+-]?\.?(?:nan|inf(?:inity)?)\b.*", re.IGNORECASE | re.DOTALL)


def _finite_number(value: object) -> float:
    if isinstance(value, bool):
        raise UnitError("expected a number, got a boolean (true/false)")
    if not isinstance(value, int | float):
        raise UnitError(f"expected a number, got {type(value).__name__}")
    try:
        number = float(value)
    except OverflowError:
        raise UnitError("number is too large for a float") from None
    if not math.isfinite(number):
        raise UnitError("NaN and infinity are not allowed", "give a finite number")
    return number


def parse_quantity(value: object) -> Quantity:
    """Turn a YAML scalar into a :class:`Quantity`.

    An int or float is a bare number: dimensionless, taken as already SI. A string is
    ``"<number> <unit>"`` with the space optional ("500ms") and the number optionally signed
    and with an exponent ("-1.5e3 mm"). A Quantity is returned unchanged. Booleans, NaN and
    infinities (including YAML's ".inf" / ".nan" spellings) are rejected with UnitError.
    """
    if isinstance(value, Quantity):
        return value
    if not isinstance(value, str):
        return Quantity(_finite_number(value), DIMENSIONLESS)
    if _NON_FINITE_RE.fullmatch(value):
        raise UnitError(f"'{value.strip()}' is not a finite number",
                        "NaN and infinity are not allowed; give a finite number")
    match = _NUMBER_RE.fullmatch(value)
    if match is None:
        raise UnitError(f"'{value.strip()}' is not a quantity",
                        "write a number followed by a unit, e.g. '0.5 m' or '500 ms'")
    number = float(match.group("number"))
    if not math.isfinite(number):
        raise UnitError(f"number '{match.group('number')}' is too large")
    unit_text = match.group("unit")
    try:
        scale, dim = _parse_unit_exact(unit_text)
    except UnitError as error:
        if error.offset is not None:
            error.offset += match.start("unit")
        raise
    return Quantity(_to_si(number, scale), dim)


def _has_unit(value: str) -> bool:
    match = _NUMBER_RE.fullmatch(value)
    return bool(match and match.group("unit"))


def convert(value: object, expected: Dim) -> float:
    """Convert a YAML value to an SI float of dimension ``expected``.

    A bare number (int/float, a string holding only a number, or a dimensionless Quantity) is
    taken as already SI in the expected dimension. Anything with a unit must have exactly that
    dimension,
    else UnitError("expected a duration (s), got a length (m)").
    """
    quantity = parse_quantity(value)
    if isinstance(value, str):
        bare = not _has_unit(value)
    else:
        # parse_quantity(5) yields a dimensionless Quantity; it still stands for a bare number.
        bare = quantity.dim.is_dimensionless()
    if bare or quantity.dim == expected:
        return quantity.value
    raise UnitError(
        f"expected {describe(expected, article=True, unit=True)}, "
        f"got {describe(quantity.dim, article=True, unit=True)}",
        f"write it in {expected}" if not expected.is_dimensionless() else "drop the unit",
    )
