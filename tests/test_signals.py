"""Tests for missionlang.signals: signal specs, catalogues and the standard interface."""

from __future__ import annotations

import pytest

from missionlang.signals import (
    RESERVED_WORDS,
    STANDARD_SIGNALS,
    SignalCatalogue,
    SignalSpec,
    SignalType,
)
from missionlang.units import (
    ANGLE,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    PERCENT,
    TIME,
    VELOCITY,
    VOLTAGE,
    Dim,
    parse_unit,
)

F, INT, B = SignalType.FLOAT, SignalType.INT, SignalType.BOOL

REQUIRED = [
    ("t", F, TIME, "core"),
    ("state.time_s", F, TIME, "core"),
    ("battery.percent", F, PERCENT, None),
    ("battery.voltage", F, VOLTAGE, None),
    ("autopilot.sdk_mode", B, DIMENSIONLESS, None),
    ("autopilot.armed", B, DIMENSIONLESS, None),
    ("pose.x", F, LENGTH, None),
    ("pose.y", F, LENGTH, None),
    ("pose.z", F, LENGTH, None),
    ("pose.roll", F, ANGLE, None),
    ("pose.pitch", F, ANGLE, None),
    ("pose.yaw", F, ANGLE, None),
    ("velocity.x", F, VELOCITY, None),
    ("velocity.y", F, VELOCITY, None),
    ("velocity.z", F, VELOCITY, None),
    ("speed", F, VELOCITY, None),
    ("arm.powered", B, DIMENSIONLESS, None),
    ("arm.joint1", F, ANGLE, None),
    ("arm.joint2", F, ANGLE, None),
    ("gripper.engaged", B, DIMENSIONLESS, None),
    ("camera.markers_visible", INT, DIMENSIONLESS, None),
    ("estimator.thrust_gain", F, Dim(m=1, s=-2), "estimator"),
    ("estimator.contact_force.x", F, FORCE, "estimator"),
    ("estimator.contact_force.y", F, FORCE, "estimator"),
    ("estimator.contact_force.z", F, FORCE, "estimator"),
    ("estimator.contact_force", F, FORCE, "estimator"),
    ("tracking.error", F, LENGTH, None),
]


@pytest.mark.parametrize(("name", "kind", "dim", "source"), REQUIRED)
def test_standard_signal(name: str, kind: SignalType, dim: Dim, source: str | None) -> None:
    spec = STANDARD_SIGNALS[name]
    assert spec.name == name
    assert spec.type is kind
    assert spec.dim == dim
    assert spec.doc
    if source is not None:
        assert spec.source == source
    assert spec.source in ("adapter", "estimator", "core") or spec.source.startswith("behavior:")


def test_standard_signal_units_are_si() -> None:
    for spec in STANDARD_SIGNALS.values():
        scale, dim = parse_unit(spec.unit)
        assert scale == 1.0
        assert dim == spec.dim


def test_signal_type_values() -> None:
    assert [member.value for member in SignalType] == ["float", "int", "bool", "records"]
    assert SignalType.INT.is_numeric and SignalType.FLOAT.is_numeric
    assert not SignalType.BOOL.is_numeric


def test_spec_defaults_and_dim() -> None:
    spec = SignalSpec("arm.torque", F, "N*m")
    assert spec.doc == "" and spec.source == "core"
    assert spec.dim == FORCE * LENGTH
    assert SignalSpec("count", INT).dim == DIMENSIONLESS
    assert SignalSpec("gain", F, "1").dim == DIMENSIONLESS


def test_spec_is_frozen_and_comparable() -> None:
    spec = SignalSpec("a.b", F, "m", "doc", "adapter")
    with pytest.raises(AttributeError):
        spec.name = "c"  # type: ignore[misc]
    assert spec == SignalSpec("a.b", F, "m", "doc", "adapter")
    assert hash(spec) == hash(SignalSpec("a.b", F, "m", "doc", "adapter"))
    assert "_dim" not in repr(spec)


@pytest.mark.parametrize(
    "name",
    ["", "_hidden", "a.__class__", "a..b", ".a", "a.", "1x", "a-b", "pose.x y", "and",
     "pose.for", "true.x", "a.b__c"],
)
def test_spec_rejects_bad_names(name: str) -> None:
    with pytest.raises(ValueError):
        SignalSpec(name, F)


@pytest.mark.parametrize("unit", ["km", "deg", "ms", "cm/s", "mV"])
def test_spec_rejects_non_si_units(unit: str) -> None:
    with pytest.raises(ValueError, match="not SI"):
        SignalSpec("x", F, unit)


def test_spec_rejects_unknown_unit() -> None:
    with pytest.raises(ValueError, match="parsecs"):
        SignalSpec("x", F, "parsecs")


def test_bool_signal_cannot_have_unit() -> None:
    with pytest.raises(ValueError, match="bool"):
        SignalSpec("x", B, "m")


def test_spec_requires_signal_type() -> None:
    with pytest.raises(ValueError, match="SignalType"):
        SignalSpec("x", "float")  # type: ignore[arg-type]


def test_reserved_words() -> None:
    assert {"and", "or", "not", "for", "true", "false"} == RESERVED_WORDS


# --- catalogue -------------------------------------------------------------------------------


def test_catalogue_is_an_immutable_mapping() -> None:
    catalogue = SignalCatalogue([SignalSpec("a", F, "m"), SignalSpec("b", B)])
    assert len(catalogue) == 2
    assert list(catalogue) == ["a", "b"]
    assert "a" in catalogue and "zzz" not in catalogue
    assert 3 not in catalogue  # type: ignore[comparison-overlap]
    assert catalogue["a"].dim == LENGTH
    assert catalogue.get("zzz") is None
    with pytest.raises(KeyError):
        catalogue["zzz"]
    with pytest.raises(TypeError):
        catalogue["c"] = SignalSpec("c", F)  # type: ignore[index]
    assert not hasattr(catalogue, "__dict__")
    assert repr(catalogue) == "SignalCatalogue(2 signals)"
    assert SignalCatalogue() == {}


def test_catalogue_rejects_non_specs() -> None:
    with pytest.raises(TypeError):
        SignalCatalogue(["a"])  # type: ignore[list-item]


def test_merge_adds_signals_without_changing_either_side() -> None:
    extra = SignalCatalogue([SignalSpec("grasp.force", F, "N", "grip force", "behavior:grasp")])
    merged = STANDARD_SIGNALS.merge(extra)
    assert "grasp.force" in merged and "grasp.force" not in STANDARD_SIGNALS
    assert len(merged) == len(STANDARD_SIGNALS) + 1
    assert merged["pose.z"] is STANDARD_SIGNALS["pose.z"]


def test_merge_accepts_an_iterable_of_specs() -> None:
    merged = SignalCatalogue().merge([SignalSpec("a", F)])
    assert list(merged) == ["a"]


def test_merge_keeps_first_of_compatible_duplicates() -> None:
    first = SignalCatalogue([SignalSpec("x", F, "m", "first", "adapter")])
    second = SignalCatalogue([SignalSpec("x", F, "m", "second", "behavior:b")])
    assert first.merge(second)["x"].doc == "first"


@pytest.mark.parametrize(
    "other",
    [SignalSpec("pose.z", F, "N", "", "behavior:grasp"),
     SignalSpec("pose.z", INT, "m", "", "behavior:grasp")],
)
def test_merge_conflict_names_both_sources(other: SignalSpec) -> None:
    with pytest.raises(ValueError) as caught:
        STANDARD_SIGNALS.merge(SignalCatalogue([other]))
    message = str(caught.value)
    assert "pose.z" in message
    assert "'adapter'" in message and "'behavior:grasp'" in message


def test_conflict_within_one_catalogue() -> None:
    with pytest.raises(ValueError, match="redefined"):
        SignalCatalogue([SignalSpec("a", F, "m", source="x"), SignalSpec("a", B, source="y")])


@pytest.mark.parametrize(
    ("name", "first"),
    [
        ("batery.percent", "battery.percent"),
        ("battery.percnt", "battery.percent"),
        ("pose.zz", "pose.z"),
        ("pos.z", "pose.z"),
        ("armed", "autopilot.armed"),
        ("percent", "battery.percent"),
        ("joint1", "arm.joint1"),
        ("gripper.engage", "gripper.engaged"),
    ],
)
def test_suggest(name: str, first: str) -> None:
    suggestions = STANDARD_SIGNALS.suggest(name)
    assert suggestions[0] == first
    assert len(suggestions) <= 3


def test_suggest_limits_and_misses() -> None:
    assert sorted(STANDARD_SIGNALS.suggest("velocity.q")) == ["velocity.x", "velocity.y",
                                                             "velocity.z"]
    assert STANDARD_SIGNALS.suggest("completely_unrelated_thing") == []
    assert "pose.z" not in STANDARD_SIGNALS.suggest("pose.z")


def test_records_signal_has_no_unit_and_is_not_numeric() -> None:
    assert not SignalType.RECORDS.is_numeric
    with pytest.raises(ValueError, match="records signal has no unit"):
        SignalSpec("camera.things", SignalType.RECORDS, "m")
    assert STANDARD_SIGNALS["camera.detections"].type is SignalType.RECORDS
