"""Sensor health: a NaN, infinite, out-of-range or frozen sensor value is a signal, not a crash.

:class:`HealthMonitor` runs first in the runner's estimator stage, every tick, on the adapter's
observation. Signals are grouped by sensor (:data:`GROUPS`: the IMU's attitude, the position
and velocity, the battery, the arm's joints, the estimators, the camera, the depth sensor).
A group is **unhealthy** while any of its values is not a finite number (or a record with a
non-finite field), out of its range, or — for the position — frozen (every value bit for bit
the same for :data:`FROZEN_S` while the vehicle reports a speed above :data:`FROZEN_SPEED_M_S`);
the camera also when its newest frame is older than :data:`STALE_FRAME_S` (dropped frames).
While a group is unhealthy its signals hold their last good values (the estimators and the
behaviors fly on them) and ``<group>.healthy`` is false; missions route it with their policy
(an interrupt on ``not imu.healthy for 1 s``). Each change is reported with its reason
(:attr:`HealthMonitor.changes`, written to the run log as ``health`` records).

Plain and time-explicit: the standard library only; must not import the interpreter, runner,
adapters or CLI. Nothing here imports or allocates beyond the tick's small dicts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["GROUPS", "HEALTH_SIGNALS", "HealthChange", "HealthMonitor"]

#: Each sensor's signals, and the range (inclusive) a value must be in (None: any finite).
GROUPS: Mapping[str, Mapping[str, tuple[float, float] | None]] = {
    "imu": {"pose.roll": (-math.pi, math.pi), "pose.pitch": (-math.pi, math.pi),
            "pose.yaw": (-4 * math.pi, 4 * math.pi)},
    "position": {"pose.x": None, "pose.y": None, "pose.z": None, "velocity.x": (-50.0, 50.0),
                 "velocity.y": (-50.0, 50.0), "velocity.z": (-50.0, 50.0), "speed": (0.0, 90.0)},
    "battery": {"battery.percent": (0.0, 100.0), "battery.voltage": (0.0, 100.0)},
    "arm": {"arm.joint1": (-2 * math.pi, 2 * math.pi), "arm.joint2": (-2 * math.pi, 2 * math.pi)},
    "estimator": {"estimator.thrust_gain": (0.0, 100.0), "estimator.contact_force.x": None,
                  "estimator.contact_force.y": None, "estimator.contact_force.z": None,
                  "estimator.contact_force": (0.0, math.inf),
                  "estimator.external_acceleration.x": None,
                  "estimator.external_acceleration.y": None,
                  "estimator.external_acceleration.z": None},
    "camera": {"camera.detections": None},
    "depth": {"depth.points": None},
}
#: The signals the monitor publishes: ``<group>.healthy`` for each group.
HEALTH_SIGNALS = tuple(f"{group}.healthy" for group in GROUPS)
#: The numeric signals for the fast pass, with finite bounds (an unbounded one: +-1e300).
_NUMERIC = tuple((name, group, *(bounds or (-1e300, 1e300)))
                 for group, specs in GROUPS.items() if group not in ("camera", "depth")
                 for name, bounds in specs.items())
FROZEN_S = 1.0
FROZEN_SPEED_M_S = 0.1
STALE_FRAME_S = 1.0


@dataclass(frozen=True)
class HealthChange:
    t: float
    sensor: str
    healthy: bool
    reason: str


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def _bad_records(records: Any) -> str | None:
    if not isinstance(records, (list, tuple)):
        return f"not a list of records ({type(records).__name__})"
    for record in records:
        if not isinstance(record, Mapping):
            return "a record that is not a mapping"
        for key, value in record.items():
            if isinstance(value, float) and not math.isfinite(value):
                return f"a record's '{key}' is {value}"
    return None


class HealthMonitor:
    """Marks sensors unhealthy and holds their last good values (see the module's doc)."""

    def __init__(self) -> None:
        self._good: dict[str, Mapping[str, Any]] = {}  # per sensor: its last healthy table
        self._healthy = dict.fromkeys(GROUPS, True)
        self._reasons = dict.fromkeys(GROUPS, "")
        self._same_since: float | None = None
        self._last_position: tuple[Any, ...] | None = None
        self._records: dict[str, tuple[Any, str | None]] = {}
        self.changes: list[HealthChange] = []

    def healthy(self, sensor: str) -> bool:
        return self._healthy[sensor]

    def reason(self, sensor: str) -> str:
        return self._reasons[sensor]

    def update(self, t: float, signals: Mapping[str, Any]) -> Mapping[str, Any]:
        """The tick's substitutions (last good values of unhealthy sensors) and the
        ``<group>.healthy`` flags; ``changes`` lists the flips of this tick."""
        self.changes = []
        out: dict[str, Any] = {}
        suspect = self._suspect(signals)
        for group, specs in GROUPS.items():
            if group in suspect:
                reason = self._check(t, group, specs, signals)
            elif group == "position":
                reason = self._frozen(t, signals)
            elif group in ("camera", "depth"):
                reason = self._check(t, group, specs, signals)  # records, cached per frame
            else:
                reason = None
            if reason is None:
                # the tick's table itself: its values of a healthy sensor are never changed
                # afterwards (only an unhealthy one's are replaced), so a reference keeps them
                self._good[group] = signals
            else:
                good = self._good.get(group)
                if good is not None:
                    for name in specs:
                        if name in signals and name in good:
                            out[name] = good[name]
            healthy = reason is None
            if healthy != self._healthy[group]:
                self._healthy[group] = healthy
                self._reasons[group] = reason or ""
                self.changes.append(HealthChange(t, group, healthy, reason or "recovered"))
            out[f"{group}.healthy"] = healthy
        return out

    def _suspect(self, signals: Mapping[str, Any]) -> set[str]:
        """The groups with a number that is not a float or int within its range (one cheap
        pass: a NaN fails every comparison): only they get the full check."""
        suspect: set[str] = set()
        get = signals.get
        for name, group, lo, hi in _NUMERIC:
            value = get(name)
            if value is None:
                continue
            kind = type(value)
            if (kind is not float and kind is not int) or not lo <= value <= hi:
                suspect.add(group)
        return suspect

    def _check(self, t: float, group: str, specs: Mapping[str, tuple[float, float] | None],
               signals: Mapping[str, Any]) -> str | None:
        for name, bounds in specs.items():
            if name not in signals:
                continue
            value = signals[name]
            if group in ("camera", "depth"):
                # a frame's records are checked once: adapters hand the same object on
                # until the sensor's next frame (the camera's 10 Hz, the depth's 5 Hz)
                cached = self._records.get(name)
                if cached is not None and cached[0] is value:
                    bad = cached[1]
                else:
                    bad = _bad_records(value)
                    self._records[name] = (value, bad)
                if bad is not None:
                    return f"{name}: {bad}"
                continue
            if not _finite(value):
                return f"{name} is {value!r}"
            if bounds is not None and not bounds[0] <= float(value) <= bounds[1]:
                return f"{name} is {value:g}, outside [{bounds[0]:g}, {bounds[1]:g}]"
        if group == "position":
            return self._frozen(t, signals)
        if group == "camera":
            ages = [float(d["age"]) for d in signals.get("camera.detections") or ()
                    if isinstance(d, Mapping) and _finite(d.get("age"))]
            if ages and min(ages) > STALE_FRAME_S:
                return f"camera.detections: the newest frame is {min(ages):.1f} s old"
        return None

    def _frozen(self, t: float, signals: Mapping[str, Any]) -> str | None:
        names = GROUPS["position"]
        now = tuple(signals.get(n) for n in names)
        if now != self._last_position:
            self._last_position, self._same_since = now, t
            return None
        raw: Any = signals.get("speed")
        speed = float(raw) if _finite(raw) else 0.0
        if self._same_since is not None and speed > FROZEN_SPEED_M_S \
                and t - self._same_since >= FROZEN_S:
            return (f"position frozen for {t - self._same_since:.1f} s at a reported speed of "
                    f"{speed:.2f} m/s")
        return None
