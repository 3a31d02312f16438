"""Injected faults: the kinds a platform can be asked to suffer, their arguments and windows.

Owns :class:`Fault` (a kind, a start time, an optional end time and SI arguments),
:data:`FAULT_KINDS` (every kind missionlang knows: what it does, its arguments with their
units, whether it needs an end time) and :func:`fault_problems`, the check a scenario file's
``fault`` step and an adapter's ``schedule_faults`` both run. The sim adapter implements every
kind with physics (docs/faults.md); an adapter says which kinds it supports in
``Adapter.fault_kinds``.

Imports the units module only; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from missionlang.units import Dim, parse_unit

__all__ = ["FAULT_KINDS", "Fault", "FaultArg", "FaultKind", "fault_problems"]


@dataclass(frozen=True)
class FaultArg:
    """One argument of a fault kind: its dimension (None: a whole number such as a marker
    id), whether it must be given, and a doc line."""

    dim: Dim | None
    unit: str
    required: bool
    doc: str


@dataclass(frozen=True)
class FaultKind:
    name: str
    doc: str
    args: Mapping[str, FaultArg]
    # "required": the fault lasts from `at` to `until`; "optional": without `until` it lasts
    # for the run (or, for grasp_fails, the next attempt); "none": it happens once at `at`.
    window: str


_SPEED = Dim(m=1, s=-1)
_FORCE = Dim(kg=1, m=1, s=-2)
_PERCENT = parse_unit("%")[1]


def _kinds() -> Mapping[str, FaultKind]:
    rows = [
        FaultKind("marker_lost", "the camera does not report the marker (every marker when "
                  "'marker' is not given)",
                  {"marker": FaultArg(None, "", False, "marker id (default: all markers)")},
                  "required"),
        FaultKind("frame_drop", "camera frames are dropped: the last frame's detections stay, "
                  "growing older", {}, "required"),
        FaultKind("depth_lost", "the depth sensor returns no points (a glossy or sunlit wall): "
                  "depth.points is empty", {}, "required"),
        FaultKind("grasp_fails", "attach attempts of the gripper fail (without 'until': the "
                  "next attempt only)", {}, "optional"),
        FaultKind("grip_lost", "the magnet lets go of what it holds, without the release's "
                  "push: the package falls and the switch opens", {}, "none"),
        FaultKind("arm_power_off", "the arm's motors lose power (the arm sags under gravity)",
                  {}, "optional"),
        FaultKind("pilot_takeover", "the pilot flips the mode switch to manual: the autopilot "
                  "ignores commands; the pilot brakes and holds the height", {}, "optional"),
        FaultKind("battery_drop", "the battery's charge drops to 'percent' at once",
                  {"percent": FaultArg(_PERCENT, "%", True, "the charge after the drop, 0-100")},
                  "none"),
        FaultKind("external_force", "a push on the vehicle's body (a person, a tether)",
                  {"x": FaultArg(_FORCE, "N", False, "force along x (default 0)"),
                   "z": FaultArg(_FORCE, "N", False, "force along z (default 0)")},
                  "required"),
        FaultKind("imu_nan", "the IMU reports NaN: roll, pitch and yaw are NaN and the "
                  "estimators hold their last values", {}, "required"),
        FaultKind("wind_gust", "wind added to the world's (drag on the vehicle)",
                  {"x": FaultArg(_SPEED, "m/s", False, "gust speed along x (default 0)"),
                   "z": FaultArg(_SPEED, "m/s", False, "gust speed along z (default 0)")},
                  "required"),
    ]
    return MappingProxyType({k.name: k for k in rows})


#: Every fault kind, by name.
FAULT_KINDS: Mapping[str, FaultKind] = _kinds()


@dataclass(frozen=True)
class Fault:
    """A fault of ``kind`` from ``at_s`` to ``until_s`` (None: see the kind's window), with
    its arguments in SI units (a marker id as an int)."""

    kind: str
    at_s: float
    until_s: float | None = None
    args: Mapping[str, Any] = field(default_factory=dict)

    def arg(self, name: str, default: float = 0.0) -> float:
        value = self.args.get(name, default)
        return float(value)


def fault_problems(fault: Fault) -> list[str]:
    """What is wrong with ``fault`` (empty when nothing is): an unknown kind, unknown or
    missing arguments, a window the kind does not take or needs."""
    kind = FAULT_KINDS.get(fault.kind)
    if kind is None:
        return [f"unknown fault '{fault.kind}' (faults: {', '.join(sorted(FAULT_KINDS))})"]
    problems = []
    for name in fault.args:
        if name not in kind.args:
            known = ", ".join(kind.args) or "none"
            problems.append(f"fault '{fault.kind}' has no argument '{name}' (arguments: "
                            f"{known})")
    for name, spec in kind.args.items():
        if spec.required and name not in fault.args:
            problems.append(f"fault '{fault.kind}' needs the argument '{name}' ({spec.doc})")
        value = fault.args.get(name)
        if value is None:
            continue
        if spec.dim is None:
            if isinstance(value, bool) or not isinstance(value, int):
                problems.append(f"fault '{fault.kind}': '{name}' must be a whole number")
        elif isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            problems.append(f"fault '{fault.kind}': '{name}' must be a finite quantity")
    if fault.kind == "battery_drop" and isinstance(fault.args.get("percent"), (int, float)) \
            and not 0.0 <= float(fault.args["percent"]) <= 100.0:
        problems.append("fault 'battery_drop': 'percent' must be within 0-100 %")
    if kind.window == "required" and fault.until_s is None:
        problems.append(f"fault '{fault.kind}' needs 'until' (when it ends)")
    if kind.window == "none" and fault.until_s is not None:
        problems.append(f"fault '{fault.kind}' happens at once; it takes no 'until'")
    if fault.until_s is not None and fault.until_s <= fault.at_s:
        problems.append(f"fault '{fault.kind}': 'until' ({fault.until_s:g} s) must be after "
                        f"'at' ({fault.at_s:g} s)")
    return problems
