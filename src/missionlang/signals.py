"""Signal declarations: the named, typed, unit-carrying values guards can read.

This module owns :class:`SignalSpec`, the immutable :class:`SignalCatalogue` that merges
declarations from their sources (adapters, estimators, behaviours, the core), and
:data:`STANDARD_SIGNALS`, the interface every aerial-manipulator adapter and the core
estimators publish.

It depends only on the standard library and :mod:`missionlang.units`; it must not import yaml,
jsonschema, numpy, or any later pipeline stage (guards, loader, schema, compiler).
"""

from __future__ import annotations

import difflib
import enum
import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from missionlang.units import Dim, UnitError, parse_unit

__all__ = [
    "RESERVED_WORDS",
    "STANDARD_SIGNALS",
    "SignalCatalogue",
    "SignalSpec",
    "SignalType",
]

# A segment equal to a guard keyword could never be written in a guard, so such names are
# refused at declaration time rather than becoming silently unreachable.
RESERVED_WORDS: frozenset[str] = frozenset({"and", "or", "not", "for", "true", "false"})

# Leading underscores are refused because guards forbid them (they are how Python internals
# are reached); requiring a letter first keeps names valid guard identifiers.
_SEGMENT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


class SignalType(enum.Enum):
    """The runtime type of a signal's value."""

    FLOAT = "float"
    INT = "int"
    BOOL = "bool"
    # A tuple of records (mappings of str to numbers): structured perception data such as the
    # camera's marker detections. Behaviors read it; guards cannot (they compare scalars).
    RECORDS = "records"

    @property
    def is_numeric(self) -> bool:
        return self is SignalType.FLOAT or self is SignalType.INT


@dataclass(frozen=True, slots=True)
class SignalSpec:
    """Declaration of one signal.

    ``unit`` is an SI unit string as understood by :func:`missionlang.units.parse_unit`
    (``""`` or ``"1"`` for none); runtime values are in exactly that unit, so its scale must be
    1 (``"m/s"`` is fine, ``"km/h"`` or ``"deg"`` are not). ``source`` says who declares it:
    ``"adapter"``, ``"estimator"``, ``"behavior:<name>"`` or ``"core"``.
    """

    name: str
    type: SignalType
    unit: str = ""
    doc: str = ""
    source: str = "core"
    _dim: Dim = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError("a signal name must be a non-empty string")
        for segment in self.name.split("."):
            if not _SEGMENT_RE.fullmatch(segment) or "__" in segment:
                raise ValueError(
                    f"invalid signal name '{self.name}': each dot-separated part must start "
                    "with a letter and contain only letters, digits and single underscores"
                )
            if segment in RESERVED_WORDS:
                raise ValueError(
                    f"invalid signal name '{self.name}': '{segment}' is a guard keyword"
                )
        if not isinstance(self.type, SignalType):
            raise ValueError(f"signal '{self.name}': type must be a SignalType, got {self.type!r}")
        try:
            scale, dim = parse_unit(self.unit)
        except UnitError as error:
            raise ValueError(f"signal '{self.name}': {error}") from error
        if scale != 1.0:
            raise ValueError(
                f"signal '{self.name}': unit '{self.unit}' is not SI (scale {scale:g}); "
                f"declare it in {dim} and convert in the publisher"
            )
        if self.type is SignalType.BOOL and not dim.is_dimensionless():
            raise ValueError(f"signal '{self.name}': a bool signal cannot have unit '{self.unit}'")
        if self.type is SignalType.RECORDS and not dim.is_dimensionless():
            raise ValueError(f"signal '{self.name}': a records signal has no unit (its "
                             f"fields are SI and its doc says which), got '{self.unit}'")
        # Frozen dataclass: the parsed dimension is cached through object.__setattr__ so that
        # the hot guard checker does not re-parse unit strings.
        object.__setattr__(self, "_dim", dim)

    @property
    def dim(self) -> Dim:
        """The dimension of the signal's unit."""
        return self._dim


class SignalCatalogue(Mapping[str, SignalSpec]):
    """An immutable mapping from signal name to :class:`SignalSpec`.

    Declaring the same name twice is allowed when type and unit agree (the first declaration
    is kept); a conflicting redefinition raises ValueError naming both sources.
    """

    __slots__ = ("_specs",)

    def __init__(self, specs: Iterable[SignalSpec] = ()) -> None:
        table: dict[str, SignalSpec] = {}
        for spec in specs:
            if not isinstance(spec, SignalSpec):
                raise TypeError(f"expected SignalSpec, got {type(spec).__name__}")
            _add(table, spec)
        self._specs: Mapping[str, SignalSpec] = MappingProxyType(table)

    def __getitem__(self, name: str) -> SignalSpec:
        return self._specs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __repr__(self) -> str:
        return f"SignalCatalogue({len(self)} signals)"

    def merge(self, other: Iterable[SignalSpec] | SignalCatalogue) -> SignalCatalogue:
        """A new catalogue with the signals of both; ``self`` wins on compatible duplicates."""
        specs = other.values() if isinstance(other, SignalCatalogue) else other
        return SignalCatalogue([*self._specs.values(), *specs])

    def suggest(self, name: str) -> list[str]:
        """Up to three declared names close to ``name``, best first, for did-you-mean hints."""
        others = [candidate for candidate in self._specs if candidate != name]
        close = difflib.get_close_matches(name, others, n=3, cutoff=0.6)
        if close:  # only those nearly as close as the best: 'battery.percent', not also
            # 'battery.healthy', for 'batery.percent'
            def ratio(candidate: str) -> float:
                return difflib.SequenceMatcher(None, name, candidate).ratio()

            best = ratio(close[0])
            close = [c for c in close if ratio(c) >= best - 0.15]
        # A missing prefix ("percent" for "battery.percent") is a common slip that difflib
        # ranks poorly; for dotted names the same last part is only a weak hint ("pos.z").
        tail = name.rsplit(".", 1)[-1]
        same_tail = [candidate for candidate in others if candidate.rsplit(".", 1)[-1] == tail]
        ranked = same_tail + close if "." not in name else close + same_tail
        return list(dict.fromkeys(ranked))[:3]


def _add(table: dict[str, SignalSpec], spec: SignalSpec) -> None:
    existing = table.get(spec.name)
    if existing is None:
        table[spec.name] = spec
        return
    if existing.type is not spec.type or existing.dim != spec.dim:
        raise ValueError(
            f"signal '{spec.name}' is declared by {existing.source!r} as "
            f"{existing.type.value} [{existing.unit or '1'}] and redefined by {spec.source!r} "
            f"as {spec.type.value} [{spec.unit or '1'}]"
        )


def _standard() -> SignalCatalogue:
    f, i, b, r = SignalType.FLOAT, SignalType.INT, SignalType.BOOL, SignalType.RECORDS
    rows: list[tuple[str, SignalType, str, str, str]] = [
        ("t", f, "s", "core", "mission time since start"),
        ("state.time_s", f, "s", "core", "time spent in the innermost active state"),
        ("battery.percent", f, "%", "adapter", "remaining battery charge, 0-100"),
        ("battery.voltage", f, "V", "adapter", "battery pack voltage"),
        ("autopilot.sdk_mode", b, "", "adapter",
         "the pilot's mode switch hands control to the onboard computer (SDK mode)"),
        ("autopilot.armed", b, "", "adapter", "motors are armed"),
        ("pose.x", f, "m", "adapter", "position x in the mission frame"),
        ("pose.y", f, "m", "adapter", "position y in the mission frame"),
        ("pose.z", f, "m", "adapter", "position z (up) in the mission frame"),
        ("pose.roll", f, "rad", "adapter", "roll angle"),
        ("pose.pitch", f, "rad", "adapter", "pitch angle"),
        ("pose.yaw", f, "rad", "adapter", "yaw angle"),
        ("velocity.x", f, "m/s", "adapter", "velocity x in the mission frame"),
        ("velocity.y", f, "m/s", "adapter", "velocity y in the mission frame"),
        ("velocity.z", f, "m/s", "adapter", "velocity z in the mission frame"),
        ("speed", f, "m/s", "core", "magnitude of the velocity"),
        ("arm.powered", b, "", "adapter", "manipulator arm is powered"),
        ("arm.joint1", f, "rad", "adapter", "arm joint 1 angle"),
        ("arm.joint2", f, "rad", "adapter", "arm joint 2 angle"),
        ("gripper.engaged", b, "", "adapter",
         "gripper momentary switch is pressed (true only while in contact)"),
        ("camera.markers_visible", i, "", "adapter", "number of fiducial markers in view"),
        ("camera.detections", r, "", "adapter",
         "the markers of the last camera frame, one record each: id; x, y, z (m) and yaw (rad) "
         "of the marker in the mission frame; distance (m) from the camera; age (s) of the frame"),
        ("depth.points", r, "", "adapter",
         "the depth sensor's last point cloud of the region of interest, one record per point: "
         "x, y, z (m) in the mission frame; empty when the region is out of view"),
        ("estimator.thrust_gain", f, "m/s^2", "estimator",
         "estimated thrust gain kt: body-z acceleration per unit of normalised thrust command "
         "(paper eq. 10-12)"),
        # The estimator measures an external acceleration; the runner multiplies by the vehicle's
        # mass so missions can write thresholds in newtons, as the paper's figures do.
        ("estimator.contact_force.x", f, "N", "estimator", "estimated contact force x"),
        ("estimator.contact_force.y", f, "N", "estimator", "estimated contact force y"),
        ("estimator.contact_force.z", f, "N", "estimator", "estimated contact force z"),
        ("estimator.contact_force", f, "N", "estimator", "magnitude of the contact force"),
        # The same estimate as an acceleration (what eq. 15 measures, no mass needed): the
        # flight behaviors' disturbance observer reads it.
        ("estimator.external_acceleration.x", f, "m/s^2", "estimator",
         "estimated external acceleration x (contact, push, wind and drag; paper eq. 15)"),
        ("estimator.external_acceleration.y", f, "m/s^2", "estimator",
         "estimated external acceleration y"),
        ("estimator.external_acceleration.z", f, "m/s^2", "estimator",
         "estimated external acceleration z"),
        ("tracking.error", f, "m", "core", "distance between the setpoint and the pose"),
        # The health monitor's (S25): false while the sensor's values are NaN, out of range
        # or frozen; its signals then hold their last good values.
        ("imu.healthy", b, "", "core", "the IMU's attitude (pose.roll, pitch, yaw) is valid"),
        ("position.healthy", b, "", "core",
         "the position and velocity (pose.x, y, z, velocity.*, speed) are valid and not frozen"),
        ("battery.healthy", b, "", "core", "the battery's readings are valid"),
        ("arm.healthy", b, "", "core", "the arm's joint angles are valid"),
        ("estimator.healthy", b, "", "core", "the thrust-gain and contact-force estimates are "
         "valid"),
        ("camera.healthy", b, "", "core",
         "the camera's detections are valid and its newest frame at most 1 s old"),
        ("depth.healthy", b, "", "core", "the depth sensor's points are valid"),
    ]
    return SignalCatalogue(
        SignalSpec(name, kind, unit, doc, source) for name, kind, unit, source, doc in rows
    )


STANDARD_SIGNALS: SignalCatalogue = _standard()
