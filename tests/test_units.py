"""Tests for missionlang.units: dimensions, unit and quantity parsing, conversion."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from missionlang.units import (
    ACCELERATION,
    ANGLE,
    ANGULAR_VELOCITY,
    AREA,
    CURRENT,
    DIM_BY_NAME,
    DIMENSIONLESS,
    FORCE,
    FREQUENCY,
    LENGTH,
    MASS,
    PERCENT,
    POWER,
    STIFFNESS,
    TIME,
    TORQUE,
    VELOCITY,
    VOLTAGE,
    Dim,
    Quantity,
    UnitError,
    convert,
    describe,
    known_units,
    parse_quantity,
    parse_unit,
)

# Every unit the spec lists, with its exact SI scale and dimension.
SIMPLE_UNITS = [
    ("m", 1.0, LENGTH),
    ("cm", 0.01, LENGTH),
    ("mm", 0.001, LENGTH),
    ("km", 1000.0, LENGTH),
    ("kg", 1.0, MASS),
    ("g", 0.001, MASS),
    ("s", 1.0, TIME),
    ("ms", 0.001, TIME),
    ("us", 1e-6, TIME),
    ("min", 60.0, TIME),
    ("h", 3600.0, TIME),
    ("rad", 1.0, ANGLE),
    ("deg", math.pi / 180, ANGLE),
    ("Hz", 1.0, FREQUENCY),
    ("kHz", 1000.0, FREQUENCY),
    ("N", 1.0, FORCE),
    ("V", 1.0, VOLTAGE),
    ("mV", 0.001, VOLTAGE),
    ("A", 1.0, CURRENT),
    ("mA", 0.001, CURRENT),
    ("W", 1.0, POWER),
    ("%", 1.0, PERCENT),
]

COMPOUND_UNITS = [
    ("m/s", 1.0, VELOCITY),
    ("m/s^2", 1.0, ACCELERATION),
    ("m/s²", 1.0, ACCELERATION),
    ("rad/s", 1.0, ANGULAR_VELOCITY),
    ("deg/s", math.pi / 180, ANGULAR_VELOCITY),
    ("N/m", 1.0, STIFFNESS),
    ("kg*m^2", 1.0, MASS * AREA),
    ("kg·m^2", 1.0, MASS * AREA),
    ("N*m", 1.0, TORQUE),
    ("N·m", 1.0, TORQUE),
    ("1/s", 1.0, FREQUENCY),
    ("km/h", 1000 / 3600, VELOCITY),
    ("cm/s", 0.01, VELOCITY),
    ("mm/s^2", 0.001, ACCELERATION),
    ("m²", 1.0, AREA),
    ("m³", 1.0, LENGTH**3),
    ("s^-1", 1.0, FREQUENCY),
    ("kg*m/s^2", 1.0, FORCE),
    ("kg/m*s^2", 1.0, MASS / LENGTH / TIME**2),
    ("kg/(m*s^2)", 1.0, MASS / LENGTH / TIME**2),
    ("W/A", 1.0, VOLTAGE),
    ("%/s", 1.0, PERCENT / TIME),
    ("mm^2", 1e-6, AREA),
    ("1", 1.0, DIMENSIONLESS),
    ("", 1.0, DIMENSIONLESS),
]


@pytest.mark.parametrize(("text", "scale", "dim"), SIMPLE_UNITS)
def test_parse_simple_unit(text: str, scale: float, dim: Dim) -> None:
    got_scale, got_dim = parse_unit(text)
    assert got_dim == dim
    assert got_scale == pytest.approx(scale, rel=1e-15)


@pytest.mark.parametrize(("text", "scale", "dim"), COMPOUND_UNITS)
def test_parse_compound_unit(text: str, scale: float, dim: Dim) -> None:
    got_scale, got_dim = parse_unit(text)
    assert got_dim == dim
    assert got_scale == pytest.approx(scale, rel=1e-15)


def test_every_spec_unit_is_known() -> None:
    assert {text for text, _, _ in SIMPLE_UNITS} <= set(known_units())


def test_parse_unit_allows_spaces_around_operators() -> None:
    assert parse_unit(" m / s ^2 ".replace(" ^", "^")) == (1.0, ACCELERATION)


@pytest.mark.parametrize(
    ("text", "value", "dim"),
    [
        ("500 ms", 0.5, TIME),
        ("500ms", 0.5, TIME),
        ("90 deg", math.pi / 2, ANGLE),
        ("5 cm", 0.05, LENGTH),
        ("0.3 m/s", 0.3, VELOCITY),
        ("50 Hz", 50.0, FREQUENCY),
        ("2 N", 2.0, FORCE),
        ("150 g", 0.15, MASS),
        ("25 %", 25.0, PERCENT),
        ("25%", 25.0, PERCENT),
        ("9.81 m/s^2", 9.81, ACCELERATION),
        ("-1.5e3 mm", -1.5, LENGTH),
        ("+2 m", 2.0, LENGTH),
        (".5 s", 0.5, TIME),
        ("1e-3 s", 0.001, TIME),
        ("2E+1 min", 1200.0, TIME),
        ("  3 km  ", 3000.0, LENGTH),
        ("11.1 V", 11.1, VOLTAGE),
        ("250 mA", 0.25, CURRENT),
        ("2 h", 7200.0, TIME),
        ("7", 7.0, DIMENSIONLESS),
        ("180 deg/s", math.pi, ANGULAR_VELOCITY),
        ("36 km/h", 10.0, VELOCITY),
    ],
)
def test_parse_quantity(text: str, value: float, dim: Dim) -> None:
    quantity = parse_quantity(text)
    assert quantity.dim == dim
    # Exact scales make these conversions round once, so equality is exact, not approximate.
    assert quantity.value == value


@pytest.mark.parametrize("number", [0, 3, -2.5, 1e-9])
def test_parse_quantity_bare_number_is_dimensionless(number: float) -> None:
    assert parse_quantity(number) == Quantity(float(number), DIMENSIONLESS)


def test_parse_quantity_passes_quantities_through() -> None:
    quantity = Quantity(1.0, LENGTH)
    assert parse_quantity(quantity) is quantity


def test_unknown_unit_has_hint() -> None:
    with pytest.raises(UnitError) as caught:
        parse_quantity("5 parsecs")
    error = caught.value
    assert error.message == "unknown unit 'parsecs'"
    assert error.hint
    assert "m" in error.hint and "deg" in error.hint
    assert error.offset == 2
    assert isinstance(error, ValueError)


@pytest.mark.parametrize(
    ("text", "hint_part"),
    [
        ("5 seconds", "'s'"),
        ("5 hz", "'Hz'"),
        ("5 degrees", "'deg'"),
        ("5 m2", "'m^2'"),
        ("5 kgg", "'kg'"),
        ("5 percent", "'%'"),
    ],
)
def test_unknown_unit_did_you_mean(text: str, hint_part: str) -> None:
    with pytest.raises(UnitError) as caught:
        parse_quantity(text)
    assert caught.value.hint is not None
    assert hint_part in caught.value.hint


@pytest.mark.parametrize(
    "value",
    ["nan", "NaN", "inf", "-inf", "+inf", ".inf", "-.inf", ".nan", "Infinity", "inf m",
     float("nan"), float("inf"), -float("inf")],
)
def test_non_finite_rejected(value: object) -> None:
    with pytest.raises(UnitError, match="(?i)nan|infinity|finite"):
        parse_quantity(value)


@pytest.mark.parametrize("value", [True, False])
def test_bool_is_not_a_number(value: bool) -> None:
    with pytest.raises(UnitError, match="boolean"):
        parse_quantity(value)
    with pytest.raises(UnitError, match="boolean"):
        convert(value, LENGTH)


@pytest.mark.parametrize("value", [None, [1], {"a": 1}, b"5 m"])
def test_other_types_rejected(value: object) -> None:
    with pytest.raises(UnitError):
        parse_quantity(value)


@pytest.mark.parametrize(
    ("text", "offset"),
    [
        ("5 m/s/s", 5),
        ("5 m^", 2),
        ("5 m^x", 2),
        ("5 *m", 2),
        ("5 m*", 4),
        ("m", None),
        ("five m", None),
        ("5 m s", 2),
        ("5 m^99", 2),
        ("1e999 m", None),
        ("1e308 km", None),
    ],
)
def test_malformed_quantities(text: str, offset: int | None) -> None:
    with pytest.raises(UnitError) as caught:
        parse_quantity(text)
    assert caught.value.offset == offset


def test_huge_exponent_digits_do_not_crash() -> None:
    with pytest.raises(UnitError):
        parse_unit("m^" + "9" * 5000)


def test_int_too_large_for_float() -> None:
    with pytest.raises(UnitError, match="too large"):
        parse_quantity(10**400)


def test_unit_error_str_includes_hint() -> None:
    error = UnitError("unknown unit 'x'", "did you mean 's'?")
    assert str(error) == "unknown unit 'x' (did you mean 's'?)"
    assert str(UnitError("plain")) == "plain"


def test_parse_unit_rejects_non_string() -> None:
    with pytest.raises(UnitError):
        parse_unit(5)  # type: ignore[arg-type]


# --- Dim -------------------------------------------------------------------------------------


def test_dim_arithmetic() -> None:
    assert LENGTH / TIME == VELOCITY
    assert VELOCITY / TIME == ACCELERATION
    assert MASS * ACCELERATION == FORCE
    assert LENGTH**2 == AREA
    assert TIME**-1 == FREQUENCY
    assert FORCE**0 == DIMENSIONLESS
    assert DIMENSIONLESS * LENGTH == LENGTH
    assert Dim(m=1, s=-1) == VELOCITY


def test_dim_pow_needs_int() -> None:
    with pytest.raises(TypeError):
        LENGTH ** 0.5  # type: ignore[operator]  # noqa: B018
    with pytest.raises(TypeError):
        LENGTH ** True  # noqa: B018 - bool is an int to the type checker, not to Dim


def test_dim_mul_with_other_types_is_unsupported() -> None:
    with pytest.raises(TypeError):
        LENGTH * 2  # type: ignore[operator]  # noqa: B018
    with pytest.raises(TypeError):
        LENGTH / "s"  # type: ignore[operator]  # noqa: B018


def test_is_dimensionless() -> None:
    assert DIMENSIONLESS.is_dimensionless()
    assert (LENGTH / LENGTH).is_dimensionless()
    assert not ANGLE.is_dimensionless()
    assert not PERCENT.is_dimensionless()


def test_dim_is_frozen_and_hashable() -> None:
    with pytest.raises(AttributeError):
        LENGTH.m = 2  # type: ignore[misc]
    assert {LENGTH: 1}[Dim(m=1)] == 1


@pytest.mark.parametrize(
    ("dim", "text"),
    [
        (DIMENSIONLESS, "1"),
        (LENGTH, "m"),
        (MASS, "kg"),
        (TIME, "s"),
        (ANGLE, "rad"),
        (PERCENT, "%"),
        (VELOCITY, "m/s"),
        (ACCELERATION, "m/s^2"),
        (FORCE, "N"),
        (FREQUENCY, "Hz"),
        (VOLTAGE, "V"),
        (POWER, "W"),
        (ANGULAR_VELOCITY, "rad/s"),
        (TORQUE, "N*m"),
        (STIFFNESS, "N/m"),
        (AREA, "m^2"),
        (MASS * AREA, "kg*m^2"),
        (FORCE / AREA, "N/m^2"),
        (FORCE * TIME, "N*s"),
        (TORQUE / ANGLE, "N*m/rad"),
        (VOLTAGE / LENGTH, "V/m"),
        (TIME**-2, "1/s^2"),
        (MASS / LENGTH**3, "kg/m^3"),
        (PERCENT / TIME, "%/s"),
        (Dim(m=1, s=-1, rad=-1), "m/(s*rad)"),
    ],
)
def test_dim_str(dim: Dim, text: str) -> None:
    assert str(dim) == text


def test_dim_repr_shows_nonzero_exponents() -> None:
    assert repr(VELOCITY) == "Dim(m=1, s=-1)"
    assert repr(DIMENSIONLESS) == "Dim()"


exponents = st.integers(min_value=-3, max_value=3)


@given(st.builds(Dim, exponents, exponents, exponents, exponents, exponents, exponents))
def test_dim_str_round_trips_through_parse_unit(dim: Dim) -> None:
    scale, parsed = parse_unit(str(dim))
    assert parsed == dim
    assert scale == 1.0


@given(
    st.floats(min_value=-1e9, max_value=1e9, allow_nan=False),
    st.sampled_from([(text, scale) for text, scale, _ in SIMPLE_UNITS + COMPOUND_UNITS]),
)
def test_parse_quantity_scales_any_number(number: float, unit: tuple[str, float]) -> None:
    text, scale = unit
    quantity = parse_quantity(f"{number!r} {text}")
    assert quantity.value == pytest.approx(number * scale, rel=1e-12, abs=1e-300)


# --- describe, convert, tables ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("dim", "name"),
    [
        (TIME, "duration"),
        (LENGTH, "length"),
        (ANGLE, "angle"),
        (FREQUENCY, "frequency"),
        (FORCE, "force"),
        (VELOCITY, "speed"),
        (MASS, "mass"),
        (ACCELERATION, "acceleration"),
        (ANGULAR_VELOCITY, "angular speed"),
        (VOLTAGE, "voltage"),
        (PERCENT, "percentage"),
        (DIMENSIONLESS, "dimensionless number"),
    ],
)
def test_describe_names(dim: Dim, name: str) -> None:
    assert describe(dim) == name


def test_describe_with_article_and_unit() -> None:
    assert describe(LENGTH, article=True, unit=True) == "a length (m)"
    assert describe(ANGLE, article=True, unit=True) == "an angle (rad)"
    assert describe(ACCELERATION, article=True) == "an acceleration"
    assert describe(DIMENSIONLESS, article=True, unit=True) == "a dimensionless number"
    assert describe(MASS / LENGTH**3) == "quantity in kg/m^3"
    assert describe(MASS / LENGTH**3, article=True, unit=True) == "a quantity in kg/m^3"


def test_convert_bare_numbers_are_si() -> None:
    assert convert(2, TIME) == 2.0
    assert convert(0.5, LENGTH) == 0.5
    assert convert("3", FORCE) == 3.0
    assert convert(Quantity(4.0, DIMENSIONLESS), VELOCITY) == 4.0


def test_convert_strings_and_quantities() -> None:
    assert convert("500 ms", TIME) == 0.5
    assert convert("90 deg", ANGLE) == math.pi / 2
    assert convert(Quantity(1.5, LENGTH), LENGTH) == 1.5


def test_convert_dimension_mismatch_message() -> None:
    with pytest.raises(UnitError) as caught:
        convert("5 m", TIME)
    assert caught.value.message == "expected a duration (s), got a length (m)"
    assert caught.value.hint is not None and "s" in caught.value.hint
    with pytest.raises(UnitError, match="expected a force"):
        convert(Quantity(1.0, LENGTH), FORCE)
    with pytest.raises(UnitError, match="expected a dimensionless number, got a length"):
        convert("1 m", DIMENSIONLESS)


def test_convert_propagates_parse_errors() -> None:
    with pytest.raises(UnitError, match="parsecs"):
        convert("5 parsecs", LENGTH)
    with pytest.raises(UnitError):
        convert(float("nan"), LENGTH)


def test_dim_by_name() -> None:
    expected = {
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
        "dimensionless": DIMENSIONLESS,
    }
    for name, dim in expected.items():
        assert DIM_BY_NAME[name] == dim
    with pytest.raises(TypeError):
        DIM_BY_NAME["speed"] = LENGTH  # type: ignore[index]


def test_quantity_of_and_str() -> None:
    assert Quantity.of(5, "cm") == Quantity(0.05, LENGTH)
    assert Quantity.of(90, "deg").value == math.pi / 2
    assert str(Quantity(0.5, VELOCITY)) == "0.5 m/s"
    assert str(Quantity(3.0, DIMENSIONLESS)) == "3"
    with pytest.raises(UnitError):
        Quantity.of(True, "m")


def test_deg_scale_is_exactly_pi_over_180() -> None:
    assert Fraction(parse_quantity("180 deg").value) == Fraction(math.pi)
