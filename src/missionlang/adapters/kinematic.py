"""``kinematic``: a deterministic kinematic test double of an aerial manipulator.

Not a physics simulation (the pymunk ``sim`` adapter is): the vehicle is a point with a yaw
angle that moves toward its ``position_setpoint`` (or at its ``velocity_setpoint``) with bounded
speed and acceleration, stops on the ground (z = 0: take-off and landing are ``z`` setpoints),
turns toward ``yaw_setpoint`` at a bounded rate, and tilts as a multirotor would to make its
acceleration. The battery drains linearly with time, the autopilot is in SDK mode, the arm is
powered, the gripper switch follows ``gripper: engage | release`` and one marker is in view. It
publishes every standard signal except the two the interpreter sets itself (``t``,
``state.time_s``). Seeded Gaussian noise on pose and velocity is off by default.

Integration uses fixed sub-steps that depend only on the times asked for, so the same command
sequence gives bit-identical observations. Tests override any signal from a time on with
:meth:`KinematicAdapter.inject` (marker lost, pilot takes over, battery drop, sensor NaN).

An optional world file (YAML, read with missionlang's strict loader) sets the start pose,
limits, battery and noise; see docs/adapters.md. Imports the adapter interface, signals, units
and the loader; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

import bisect
import math
import random
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from missionlang.adapters.base import (
    INTERPRETER_SIGNALS,
    Adapter,
    AdapterError,
    CommandRejected,
)
from missionlang.diagnostics import suggestion_hint
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue
from missionlang.units import Dim, UnitError, convert

__all__ = ["COMMANDS", "KinematicAdapter", "KinematicConfig", "load_world"]

GRAVITY_M_S2 = 9.80665
# Battery voltage of a 6S LiPo pack (the DJI Matrice 100's TB47D/TB48D class used in the paper):
# 4.2 V per cell full, 3.5 V per cell at the 0 % the autopilot reports.
_CELLS = 6
_CELL_FULL_V, _CELL_EMPTY_V = 4.2, 3.5
_GROUND_Z_M = 0.005  # below this height, and slow, the vehicle counts as landed
_ARRIVED_M = 1e-4  # this close to a position setpoint (and slow), the vehicle is on it
_MIN_YAW_RATE = 0.02  # rad/s: the last bit of a turn ends instead of creeping

COMMANDS: frozenset[str] = frozenset({
    "position_setpoint",  # [x, y, z] in m (mission frame, z up); holds until replaced
    "velocity_setpoint",  # [vx, vy, vz] in m/s; replaces a position setpoint
    "yaw_setpoint",  # rad
    "gripper",  # "engage" | "release"
    "arm_joints",  # [joint1, joint2] in rad
})


@dataclass(frozen=True)
class KinematicConfig:
    """Every number of the model, in SI units. A world file overrides any of them."""

    start_x_m: float = 0.0
    start_y_m: float = 0.0
    start_z_m: float = 0.0
    start_yaw_rad: float = 0.0
    # A loaded DJI M100-class multirotor flies indoors at 1-2 m/s with gentle accelerations.
    max_speed_m_s: float = 2.0
    max_accel_m_s2: float = 2.0
    max_yaw_rate_rad_s: float = math.radians(60.0)
    position_gain_1_s: float = 1.5  # desired speed per metre of position error
    min_approach_speed_m_s: float = 0.05
    yaw_gain_1_s: float = 2.0
    arm_joint_rate_rad_s: float = 1.0
    # About 20 minutes of flight on a full pack, as the paper's platform with its arm.
    battery_start_percent: float = 100.0
    battery_drain_percent_s: float = 100.0 / 1200.0
    markers_visible: int = 1
    noise_position_m: float = 0.0  # standard deviations; 0 turns the noise off
    noise_velocity_m_s: float = 0.0
    noise_yaw_rad: float = 0.0
    max_step_s: float = 0.01  # integration sub-step bound


# World-file keys: (config field, dimension of the value).
_M, _MS, _MS2 = Dim(m=1), Dim(m=1, s=-1), Dim(m=1, s=-2)
_RAD, _RADS, _PCT, _PCTS = Dim(rad=1), Dim(rad=1, s=-1), Dim(pct=1), Dim(pct=1, s=-1)
_S, _HZ, _ONE = Dim(s=1), Dim(s=-1), Dim()
_WORLD_KEYS: dict[str, dict[str, tuple[str, Dim]]] = {
    "start": {"x": ("start_x_m", _M), "y": ("start_y_m", _M), "z": ("start_z_m", _M),
              "yaw": ("start_yaw_rad", _RAD)},
    "limits": {"max_speed": ("max_speed_m_s", _MS), "max_accel": ("max_accel_m_s2", _MS2),
               "max_yaw_rate": ("max_yaw_rate_rad_s", _RADS),
               "position_gain": ("position_gain_1_s", _HZ), "yaw_gain": ("yaw_gain_1_s", _HZ),
               "min_approach_speed": ("min_approach_speed_m_s", _MS),
               "arm_joint_rate": ("arm_joint_rate_rad_s", _RADS)},
    "battery": {"start": ("battery_start_percent", _PCT),
                "drain": ("battery_drain_percent_s", _PCTS)},
    "noise": {"position": ("noise_position_m", _M), "velocity": ("noise_velocity_m_s", _MS),
              "yaw": ("noise_yaw_rad", _RAD)},
    "camera": {"markers_visible": ("markers_visible", _ONE)},
    "integration": {"max_step": ("max_step_s", _S)},
}

_CLEAR = object()  # an inject() entry that ends the override


class KinematicAdapter(Adapter):
    name = "kinematic"
    summary = "Deterministic kinematic test double: bounded-speed point vehicle, linear battery."

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = ()) -> None:
        super().__init__(seed=seed, world=world, rate_hz=rate_hz, events=events)
        config = KinematicConfig()
        if self.world is not None:
            config = load_world(self.world, config)
        self.config = config
        self._rng = random.Random(self.seed)
        self._catalogue = SignalCatalogue(
            spec for name, spec in STANDARD_SIGNALS.items() if name not in INTERPRETER_SIGNALS)
        self._overrides: dict[str, list[tuple[float, Any]]] = {}
        self._last: tuple[float, dict[str, Any]] | None = None
        self._closed = False
        self.reset()

    # ------------------------------------------------------------------ interface
    def signals(self) -> SignalCatalogue:
        return self._catalogue

    def capabilities(self) -> frozenset[str]:
        return COMMANDS

    def observe(self, t: float) -> Mapping[str, Any]:
        repeated = self._repeat_or_check(self._last, t)
        if repeated is not None:
            return repeated
        self._advance(t)
        values = self._values(t)
        self._last = (t, values)
        return dict(values)

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        problems: list[str] = []
        for key, value in commands.items():
            problem = self._apply(key, value)
            if problem:
                problems.append(problem)
        if problems:
            raise CommandRejected(problems)

    def close(self) -> None:
        self._closed = True

    # ------------------------------------------------------------------ test hooks
    def inject(self, t: float, signal: str, value: Any) -> None:
        """From time ``t`` on, publish ``value`` for ``signal`` instead of the model's value;
        ``value=None`` ends the override at ``t``. Injections may be given in any order."""
        if signal not in self._catalogue:
            raise ValueError(f"kinematic: no signal '{signal}' to inject; "
                             + suggestion_hint(signal, self._catalogue, "signals"))
        entries = self._overrides.setdefault(signal, [])
        keys = [e[0] for e in entries]
        entries.insert(bisect.bisect_right(keys, t), (float(t), _CLEAR if value is None
                                                      else value))

    def reset(self) -> None:
        """Back to the start pose and a full setpoint hold (injections are kept)."""
        c = self.config
        self._t = 0.0
        self._p = [c.start_x_m, c.start_y_m, c.start_z_m]
        self._v = [0.0, 0.0, 0.0]
        self._a = [0.0, 0.0, 0.0]
        self._yaw = c.start_yaw_rad
        self._mode = "hold"  # hold | position | velocity
        self._target = list(self._p)
        self._v_target = [0.0, 0.0, 0.0]
        self._yaw_target = c.start_yaw_rad
        self._joints = [0.0, 0.0]
        self._joint_targets = [0.0, 0.0]
        self._gripper = False
        self._last = None

    # ------------------------------------------------------------------ model
    def _advance(self, t: float) -> None:
        span = t - self._t
        if span <= 0:
            return
        steps = max(1, math.ceil(span / self.config.max_step_s - 1e-9))
        h = span / steps
        for _ in range(steps):
            if self._at_rest():  # nothing moves until the next command: skip the rest
                self._a = [0.0, 0.0, 0.0]
                break
            self._step(h)
        self._t = t

    def _at_rest(self) -> bool:
        if any(self._v) or self._yaw != self._yaw_target or self._joints != self._joint_targets:
            return False
        if self._mode == "velocity":
            return not any(self._v_target) or (self._v_target[0] == self._v_target[1] == 0.0
                                               and self._v_target[2] < 0 and self._p[2] == 0.0)
        return self._mode == "hold" or self._p == self._target

    def _step(self, h: float) -> None:
        c = self.config
        p, v = self._p, self._v
        if self._mode == "velocity":
            desired = _clamp_norm(self._v_target, c.max_speed_m_s)
        else:
            error = [self._target[i] - p[i] for i in range(3)]
            distance = _norm(error)
            if distance < _ARRIVED_M and _norm(v) <= c.max_accel_m_s2 * h:
                # Close, and slow enough to stop within the acceleration bound: settle on the
                # setpoint exactly (a touch-down ends at z = 0, not a millimetre above it).
                p[:] = self._target
                v[:] = [0.0, 0.0, 0.0]
                desired = [0.0, 0.0, 0.0]
            else:
                # The sqrt term lets the vehicle brake in time at max_accel (no overshoot);
                # the minimum approach speed makes it arrive instead of creeping forever.
                speed = min(c.max_speed_m_s,
                            max(c.position_gain_1_s * distance, c.min_approach_speed_m_s),
                            math.sqrt(2.0 * c.max_accel_m_s2 * distance))
                desired = [e / distance * speed for e in error]
        accel = _clamp_norm([(desired[i] - v[i]) / h for i in range(3)], c.max_accel_m_s2)
        for i in range(3):
            v[i] += accel[i] * h
            p[i] += v[i] * h
        if p[2] <= 0.0:  # the ground
            p[2] = 0.0
            if v[2] < 0.0:
                v[2] = 0.0
                accel[2] = 0.0
        self._a = accel
        yaw_error = _wrap(self._yaw_target - self._yaw)
        if yaw_error:
            rate = min(c.max_yaw_rate_rad_s, max(c.yaw_gain_1_s * abs(yaw_error), _MIN_YAW_RATE))
            if abs(yaw_error) <= rate * h:  # arrives within this step
                self._yaw = self._yaw_target
            else:
                self._yaw = _wrap(self._yaw + math.copysign(rate * h, yaw_error))
        step = c.arm_joint_rate_rad_s * h
        for i in range(2):
            d = self._joint_targets[i] - self._joints[i]
            self._joints[i] += max(-step, min(step, d))

    def _landed(self) -> bool:
        return self._p[2] <= _GROUND_Z_M and _norm(self._v) < 0.01

    def _values(self, t: float) -> dict[str, Any]:
        c = self.config
        x, y, z = self._p
        vx, vy, vz = self._v
        yaw = self._yaw
        if c.noise_position_m > 0:
            x, y, z = (x + self._rng.gauss(0.0, c.noise_position_m),
                       y + self._rng.gauss(0.0, c.noise_position_m),
                       max(0.0, z + self._rng.gauss(0.0, c.noise_position_m)))
        if c.noise_velocity_m_s > 0:
            vx, vy, vz = (vx + self._rng.gauss(0.0, c.noise_velocity_m_s),
                          vy + self._rng.gauss(0.0, c.noise_velocity_m_s),
                          vz + self._rng.gauss(0.0, c.noise_velocity_m_s))
        if c.noise_yaw_rad > 0:
            yaw = _wrap(yaw + self._rng.gauss(0.0, c.noise_yaw_rad))
        # Tilt of a multirotor making this acceleration (body frame: x forward, z up).
        ax, ay, _ = self._a
        cy, sy = math.cos(self._yaw), math.sin(self._yaw)
        forward, left = cy * ax + sy * ay, -sy * ax + cy * ay
        percent = max(0.0, c.battery_start_percent - c.battery_drain_percent_s * t)
        cell = _CELL_EMPTY_V + (_CELL_FULL_V - _CELL_EMPTY_V) * min(percent, 100.0) / 100.0
        lifting = ((self._mode == "velocity" and self._v_target[2] > 0)
                   or (self._mode == "position" and self._target[2] > _GROUND_Z_M))
        if self._mode == "position":
            tracking = _norm([self._target[i] - self._p[i] for i in range(3)])
        else:
            tracking = 0.0
        values: dict[str, Any] = {
            "battery.percent": percent,
            "battery.voltage": _CELLS * cell,
            "autopilot.sdk_mode": True,
            "autopilot.armed": lifting or not self._landed(),
            "pose.x": x, "pose.y": y, "pose.z": z,
            "pose.roll": math.atan2(-left, GRAVITY_M_S2),
            "pose.pitch": math.atan2(forward, GRAVITY_M_S2),
            "pose.yaw": yaw,
            "velocity.x": vx, "velocity.y": vy, "velocity.z": vz,
            "speed": math.sqrt(vx * vx + vy * vy + vz * vz),
            "arm.powered": True,
            "arm.joint1": self._joints[0], "arm.joint2": self._joints[1],
            "gripper.engaged": self._gripper,
            "camera.markers_visible": int(c.markers_visible),
            "camera.detections": (),  # a test double sees no markers, only counts them
            "depth.points": (),
            "estimator.thrust_gain": 1.0,
            "estimator.contact_force.x": 0.0,
            "estimator.contact_force.y": 0.0,
            "estimator.contact_force.z": 0.0,
            "estimator.contact_force": 0.0,
            "tracking.error": tracking,
        }
        for name, entries in self._overrides.items():
            i = bisect.bisect_right([e[0] for e in entries], t + 1e-12)
            if i and entries[i - 1][1] is not _CLEAR:
                values[name] = entries[i - 1][1]
        return values

    # ------------------------------------------------------------------ commands
    def _apply(self, key: str, value: Any) -> str | None:
        if key == "position_setpoint":
            vec = _vector(value, 3)
            if vec is None:
                return f"position_setpoint must be [x, y, z] in m, got {value!r}"
            self._mode, self._target = "position", vec
        elif key == "velocity_setpoint":
            vec = _vector(value, 3)
            if vec is None:
                return f"velocity_setpoint must be [vx, vy, vz] in m/s, got {value!r}"
            self._mode, self._v_target = "velocity", vec
        elif key == "yaw_setpoint":
            if not _finite(value):
                return f"yaw_setpoint must be a number in rad, got {value!r}"
            self._yaw_target = _wrap(float(value))
        elif key == "gripper":
            if value not in ("engage", "release"):
                return f"gripper must be 'engage' or 'release', got {value!r}"
            self._gripper = value == "engage"
        elif key == "arm_joints":
            vec = _vector(value, 2)
            if vec is None:
                return f"arm_joints must be [joint1, joint2] in rad, got {value!r}"
            self._joint_targets = vec
        else:
            return (f"the kinematic adapter has no command '{key}'; "
                    + suggestion_hint(key, COMMANDS, "commands"))
        return None


def load_world(path: Path, base: KinematicConfig | None = None) -> KinematicConfig:
    """A KinematicConfig from a world file; every problem is an AdapterError with
    file:line:column."""
    from missionlang.loader import load_file

    base = base or KinematicConfig()
    if not path.is_file():
        raise AdapterError(f"kinematic: no such world file: {path}")
    loaded = load_file(path, str(path))
    if not loaded.ok:
        d = loaded.diagnostics[0]
        raise AdapterError(f"{d.file}:{d.line}:{d.column}: {d.message}", d.hint)
    data = loaded.data

    def fail(where: tuple[str, ...], message: str, hint: str | None = None, *,
             key: bool = False) -> AdapterError:
        m = loaded.source.mark(where, key=key)
        return AdapterError(f"{path}:{m.line}:{m.column}: {message}", hint)

    if not isinstance(data, dict):
        raise fail((), "a kinematic world file is a mapping of sections",
                   "sections: " + ", ".join(_WORLD_KEYS))
    changes: dict[str, Any] = {}
    for section, body in data.items():
        if section in ("missionlang", "name", "description"):
            continue
        keys = _WORLD_KEYS.get(section)
        if keys is None:
            raise fail((section,), f"unknown section '{section}'",
                       suggestion_hint(section, _WORLD_KEYS, "sections"), key=True)
        if not isinstance(body, dict):
            raise fail((section,), f"'{section}' must be a mapping")
        for key, raw in body.items():
            spec = keys.get(key)
            if spec is None:
                raise fail((section, key), f"unknown key '{section}.{key}'",
                           suggestion_hint(key, keys, f"keys of '{section}'"), key=True)
            field_name, dim = spec
            try:
                value = convert(raw, dim)
            except UnitError as exc:
                raise fail((section, key), f"{section}.{key}: {exc.message}", exc.hint) from None
            changes[field_name] = value
    names = {f.name for f in fields(KinematicConfig)}
    assert set(changes) <= names
    config = replace(base, **changes)
    for positive in ("max_speed_m_s", "max_accel_m_s2", "max_yaw_rate_rad_s", "max_step_s",
                     "position_gain_1_s", "yaw_gain_1_s", "arm_joint_rate_rad_s",
                     "min_approach_speed_m_s"):
        if not getattr(config, positive) > 0:
            raise AdapterError(f"{path}: {positive} must be positive")
    return replace(config, markers_visible=int(config.markers_visible))


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def _vector(value: Any, n: int) -> list[float] | None:
    if hasattr(value, "tolist"):  # numpy arrays, without importing numpy
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != n \
            or not all(_finite(v) for v in value):
        return None
    return [float(v) for v in value]


def _norm(vec: Sequence[float]) -> float:
    return math.sqrt(sum(c * c for c in vec))


def _clamp_norm(vec: list[float], bound: float) -> list[float]:
    n = _norm(vec)
    return [c * bound / n for c in vec] if n > bound else vec


def _wrap(angle: float) -> float:
    """An angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
