"""The acceleration-based trajectory-tracking controller (paper section III-A, eq. 1-6 and 10).

Owns the conversion of a desired acceleration into roll, pitch and thrust for the current yaw
(:func:`rpyt_from_acceleration`), the controller :class:`AccelerationController`, the per-tick
records it exchanges (:class:`VehicleState`, :class:`TrackingReference`, :class:`RPYTCommand`)
and the :class:`Controller` protocol any tracking controller (the MPC too) implements.

Conventions, fixed here for the whole control layer:

* World frame z up, gravity g = (0, 0, −9.81) m/s².
* Attitude R = R_z(ψ) R_y(θ) R_x(φ): intrinsic Z-Y'-X'' (yaw, then pitch, then roll) Euler
  angles, as in the paper's eq. 2.
* The vehicle's acceleration is a = R e3 u_t + g, with u_t ≥ 0 the body-z acceleration
  (thrust per mass). The paper's eq. 2 writes "− g" and eq. 3 "+ g" with g already pointing
  down; taken literally they contradict each other (and gravity). We use the physical
  convention, so u_t = ‖a_d − g‖ (eq. 3) and the thrust direction is (a_d − g) / u_t.

:func:`attitude_feedforward` turns a reference's acceleration, jerk and snap into the
acceleration to command so that an autopilot whose attitude lags the command
(:class:`AttitudeResponse`, the second-order response the MPC models) still produces the
reference's acceleration; the controller itself stays eq. 1-6.

The per-call path is pure Python (``math``, no numpy): for 3-vectors numpy's per-call overhead
dominates (benchmarks/bench_control.py measures both). Imports only the standard library and
:mod:`missionlang.control.config`; must not import numpy, the estimators, the interpreter,
the runner, the adapters or the CLI.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from missionlang.control.config import GRAVITY_M_S2, AccelerationControllerConfig

__all__ = [
    "AccelerationController",
    "AttitudeResponse",
    "Controller",
    "RPYTCommand",
    "TrackingReference",
    "Vec3",
    "VehicleState",
    "attitude_feedforward",
    "body_rates_from_rpy_rates",
    "rotation_zyx",
    "rpy_rates_from_body_rates",
    "rpyt_from_acceleration",
    "wrap_angle_rad",
]

Vec3 = tuple[float, float, float]

_TWO_PI = 2.0 * math.pi
# The smallest vertical thrust component the controller asks for. A request to fall faster
# than gravity has no upright solution; flooring the vertical part keeps the thrust direction
# defined (level attitude) and the thrust clamp then gives the minimum thrust.
_MIN_VERTICAL_M_S2 = 1e-6


def wrap_angle_rad(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [−π, π)."""
    return (angle_rad + math.pi) % _TWO_PI - math.pi


def rotation_zyx(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[Vec3, Vec3, Vec3]:
    """The rotation matrix R_z(yaw) R_y(pitch) R_x(roll) as three rows (world ← body)."""
    sr, cr = math.sin(roll_rad), math.cos(roll_rad)
    sp, cp = math.sin(pitch_rad), math.cos(pitch_rad)
    sy, cy = math.sin(yaw_rad), math.cos(yaw_rad)
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


def rpyt_from_acceleration(a_d: Iterable[float], yaw: float) -> tuple[float, float, float]:
    """Roll, pitch (rad) and thrust u_t (m/s², body-z acceleration) that produce the world-frame
    acceleration ``a_d`` (m/s²) at yaw ``yaw`` (rad): the paper's eq. 3-5, no saturation.

    Convention: a = R_z(ψ) R_y(θ) R_x(φ) e3 u_t + g with g = (0, 0, −9.81) m/s² (ZYX Euler
    angles). The paper's eq. 2-3 signs around g are inconsistent ("− g" in eq. 2, "+ g" in
    eq. 3, with g pointing down); this is the physical reading, so u_t = ‖a_d − g‖ and the
    thrust direction is n = (a_d − g) / u_t. Then

    * φ = asin(n_x sin ψ − n_y cos ψ)                      (eq. 4), in [−π/2, π/2];
    * θ = atan2(n_x cos ψ + n_y sin ψ, n_z)                (eq. 5: its cos φ factors cancel
      because cos φ ≥ 0), in (−π, π], so every direction, even an inverted one, round-trips.

    Raises ``ValueError`` when a_d = g (free fall: no thrust direction).
    """
    ax, ay, az = a_d
    fz = az + GRAVITY_M_S2
    thrust = math.sqrt(ax * ax + ay * ay + fz * fz)
    if thrust == 0.0:
        raise ValueError("a_d equals gravity (free fall): the thrust direction is undefined")
    sy, cy = math.sin(yaw), math.cos(yaw)
    # Clamped because rounding can push |sin| a few ulp past 1 for a horizontal thrust.
    sin_roll = max(-1.0, min(1.0, (ax * sy - ay * cy) / thrust))
    return math.asin(sin_roll), math.atan2(ax * cy + ay * sy, fz), thrust


@dataclass(frozen=True)
class AttitudeResponse:
    """How the autopilot's roll and pitch follow their commands: after ``delay_s``, each axis
    is the second-order response ξ̈ = K_p (ξ_d − ξ) − K_d ξ̇ (docs/vehicle.md, the sim's
    autopilot). The gains are the original's quad-MPC model (aa §6.9, ``QuadModelParams`` of
    :mod:`missionlang.control.mpc_model`: K_p 16 /s² for both, K_d 8.17 /s roll, 7.0 /s
    pitch, i.e. ω_n 4 rad/s with ζ 1.02 and 0.875); the delay is the sim's command delay
    (20 ms, aa §9.3 ``delay_send_time`` 0.02)."""

    kp_roll_per_s2: float = 16.0
    kd_roll_per_s: float = 8.17
    kp_pitch_per_s2: float = 16.0
    kd_pitch_per_s: float = 7.0
    delay_s: float = 0.02

    def __post_init__(self) -> None:
        for name in ("kp_roll_per_s2", "kd_roll_per_s", "kp_pitch_per_s2", "kd_pitch_per_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0.0):
            raise ValueError(f"delay_s must be non-negative and finite, got {self.delay_s!r}")


def attitude_feedforward(acceleration: Vec3, jerk: Vec3, snap: Vec3, yaw_rad: float,
                         response: AttitudeResponse, max_lead_m_s2: float = math.inf) -> Vec3:
    """The acceleration to command (m/s², world frame) for the reference's ``acceleration``,
    ``jerk`` and ``snap`` at one instant, so that the attitude, lagging its command by
    ``response``'s second-order dynamics, tilts the thrust as the reference needs.

    Horizontally the vehicle's acceleration follows its tilt (a ≈ g θ for small angles), so
    it follows the commanded acceleration through the same response: the command inverts it,
    a_cmd = a + (K_d / K_p) ȧ + ä / K_p, per heading axis (forward through pitch, left
    through roll, at yaw ``yaw_rad``). The vertical acceleration is the thrust's, which acts
    at once: ``acceleration[2]`` unchanged. The lead (the jerk and snap terms) is limited to
    the norm ``max_lead_m_s2``: a reference much faster than the attitude's ω_n would ask for
    tilts the autopilot cannot follow. The command delay is not in here: sample the
    reference ``response.delay_s`` (and half a control tick) ahead."""
    ax, ay, az = acceleration
    jx, jy, _ = jerk
    sx, sy, _ = snap
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    r = response
    # Heading frame: forward (pitch) and left (roll) parts of the lead.
    fwd = (r.kd_pitch_per_s * (jx * c + jy * s) + (sx * c + sy * s)) / r.kp_pitch_per_s2
    left = (r.kd_roll_per_s * (-jx * s + jy * c) + (-sx * s + sy * c)) / r.kp_roll_per_s2
    norm = math.hypot(fwd, left)
    if norm > max_lead_m_s2:
        fwd *= max_lead_m_s2 / norm
        left *= max_lead_m_s2 / norm
    return (ax + fwd * c - left * s, ay + fwd * s + left * c, az)


# The per-tick records are plain (mutable) slotted dataclasses: one of each is built every
# control tick, and a frozen dataclass costs four times as much to build (0.62 µs against
# 0.16 µs for five fields on the reference machine), a third of the controller's whole budget.
@dataclass(slots=True)
class VehicleState:
    """What the controller measures. Vectors are world frame (z up)."""

    position_m: Vec3
    velocity_m_s: Vec3
    yaw_rad: float
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    # Body angular velocity ω (paper section III-A's state x = (p, R, v, ω)); unused by the
    # acceleration controller, carried for the MPC.
    angular_velocity_rad_s: Vec3 = (0.0, 0.0, 0.0)
    # The current thrust-gain estimate k_t (eq. 10-12), m/s² per unit of normalised command.
    # None: use the controller's configured value.
    thrust_gain_m_s2: float | None = None


@dataclass(slots=True)
class TrackingReference:
    """The reference at one instant: p_r, ṗ_r, a_r = p̈_r (eq. 1), ψ_r and ψ̇_r (eq. 6)."""

    position_m: Vec3
    velocity_m_s: Vec3 = (0.0, 0.0, 0.0)
    acceleration_m_s2: Vec3 = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    yaw_rate_rad_s: float = 0.0

    @classmethod
    def from_sample(cls, sample: tuple[Iterable[float], Iterable[float], Iterable[float]],
                    yaw_rad: float = 0.0, yaw_rate_rad_s: float = 0.0) -> TrackingReference:
        """From a trajectory's ``sample(t)`` (three 3-vectors, numpy arrays or sequences),
        converted to Python floats, on which :meth:`AccelerationController.update` is fastest."""
        p, v, a = sample
        return cls(_vec3(p), _vec3(v), _vec3(a), float(yaw_rad), float(yaw_rate_rad_s))


@dataclass(slots=True)
class RPYTCommand:
    """What the autopilot receives: desired roll, pitch, yaw rate and thrust.

    ``thrust_normalised`` is the autopilot's command u in its 0-100 range (eq. 10), after
    saturation; ``thrust_m_s2`` = k_t u is the body-z acceleration that command asks for.
    """

    roll_rad: float
    pitch_rad: float
    yaw_rate_rad_s: float
    thrust_normalised: float
    thrust_m_s2: float


@runtime_checkable
class Controller(Protocol):
    """A tracking controller: one command per call, time passed in, never read from a clock.

    Implemented by :class:`AccelerationController` and by the MPC, so either can drive the
    same loop.
    """

    def update(self, t: float, state: VehicleState,
               reference: TrackingReference) -> RPYTCommand:
        """The command for time ``t`` (s), the measured ``state`` and the ``reference`` at t."""
        ...


def _vec3(values: Iterable[float]) -> Vec3:
    x, y, z = values
    return float(x), float(y), float(z)


class AccelerationController:
    """The paper's acceleration-based controller (section III-A).

    Per call:

    1. a_fb = Kp e_p + Kd e_v, e_p = p_r − p, e_v = ṗ_r − v (eq. 1), limited to the norm
       ``max_feedback_acc_m_s2`` (the original's max_acc_norm, aa §6.4); a_d = a_fb + a_r.
    2. Tilt saturation: the thrust vector f = a_d − g keeps its vertical part (floored at a
       small positive value) and its horizontal part is scaled down until the tilt from
       vertical is at most ``max_tilt_rad``. Altitude is kept before lateral motion, and
       |roll|, |pitch| ≤ tilt follow (cos tilt = cos φ cos θ).
    3. Roll and pitch from eq. 4-5 for the *current* yaw (see :func:`rpyt_from_acceleration`).
    4. Thrust u_t = ‖f‖ (eq. 3) to the autopilot's normalised command u = u_t / k_t (eq. 10),
       clamped to [min, max]; the command also reports k_t u in m/s².
    5. Yaw rate ψ̇_d = k_ψ wrap(ψ_r − ψ) + ψ̇_r, clamped to ± ``max_yaw_rate_rad_s``. The
       paper's eq. 6 writes k_ψ(ψ − ψ_r), which with k_ψ > 0 turns away from the reference;
       the sign here is the original's (aa §6.4, yaw_gain · e_ψ with e = goal − current).

    The controller holds no state between calls (``t`` is accepted for the :class:`Controller`
    protocol), so it can be shared and calls can be replayed. k_t comes from
    ``state.thrust_gain_m_s2`` when set (the online estimate), else from the config.
    """

    __slots__ = ("config", "_kp_xy", "_kp_z", "_kd_xy", "_kd_z", "_k_yaw", "_max_yaw_rate",
                 "_max_fb", "_tan_tilt", "_u_min", "_u_max", "_kt")

    def __init__(self, config: AccelerationControllerConfig | None = None) -> None:
        self.config = config if config is not None else AccelerationControllerConfig()
        c = self.config
        # Copied to slots: attribute look-ups through the config would cost ~10 % per call.
        self._kp_xy = c.position_gain_xy_per_s2
        self._kp_z = c.position_gain_z_per_s2
        self._kd_xy = c.velocity_gain_xy_per_s
        self._kd_z = c.velocity_gain_z_per_s
        self._k_yaw = c.yaw_gain_per_s
        self._max_yaw_rate = c.max_yaw_rate_rad_s
        self._max_fb = c.max_feedback_acc_m_s2
        self._tan_tilt = math.tan(c.max_tilt_rad)
        self._u_min = c.min_thrust_normalised
        self._u_max = c.max_thrust_normalised
        self._kt = c.thrust_gain_m_s2

    def update(self, t: float, state: VehicleState,
               reference: TrackingReference) -> RPYTCommand:
        """The roll/pitch/yaw-rate/thrust command at time ``t`` (s)."""
        px, py, pz = state.position_m
        vx, vy, vz = state.velocity_m_s
        rx, ry, rz = reference.position_m
        rvx, rvy, rvz = reference.velocity_m_s
        kp, kd = self._kp_xy, self._kd_xy
        ax = kp * (rx - px) + kd * (rvx - vx)
        ay = kp * (ry - py) + kd * (rvy - vy)
        az = self._kp_z * (rz - pz) + self._kd_z * (rvz - vz)
        norm2 = ax * ax + ay * ay + az * az
        max_fb = self._max_fb
        if norm2 > max_fb * max_fb:
            scale = max_fb / math.sqrt(norm2)
            ax *= scale
            ay *= scale
            az *= scale
        ffx, ffy, ffz = reference.acceleration_m_s2
        # f = a_d − g: the thrust vector the vehicle must produce.
        fx = ax + ffx
        fy = ay + ffy
        fz = az + ffz + GRAVITY_M_S2
        if fz < _MIN_VERTICAL_M_S2:
            fz = _MIN_VERTICAL_M_S2
        h2 = fx * fx + fy * fy
        h_max = fz * self._tan_tilt
        if h2 > h_max * h_max:
            scale = h_max / math.sqrt(h2)
            fx *= scale
            fy *= scale
            h2 = h_max * h_max
        thrust = math.sqrt(h2 + fz * fz)
        yaw = state.yaw_rad
        sy, cy = math.sin(yaw), math.cos(yaw)
        # |(fx sy − fy cy)| ≤ sqrt(h2) < thrust (fz > 0), so asin needs no clamp here.
        roll = math.asin((fx * sy - fy * cy) / thrust)
        pitch = math.atan2(fx * cy + fy * sy, fz)

        kt = state.thrust_gain_m_s2
        if kt is None:
            kt = self._kt
        elif not kt > 0.0:
            raise ValueError(f"thrust_gain_m_s2 must be positive, got {kt!r}")
        u = thrust / kt
        if u > self._u_max:
            u = self._u_max
        elif u < self._u_min:
            u = self._u_min

        yaw_rate = (self._k_yaw * ((reference.yaw_rad - yaw + math.pi) % _TWO_PI - math.pi)
                    + reference.yaw_rate_rad_s)
        max_rate = self._max_yaw_rate
        if yaw_rate > max_rate:
            yaw_rate = max_rate
        elif yaw_rate < -max_rate:
            yaw_rate = -max_rate
        return RPYTCommand(roll, pitch, yaw_rate, u, kt * u)


# -- attitude kinematics ----------------------------------------------------------------
def rpy_rates_from_body_rates(roll_rad: float, pitch_rad: float,
                              body_rates_rad_s: Sequence[float]) -> tuple[float, float, float]:
    """ZYX Euler-angle rates (φ̇, θ̇, ψ̇) from the body angular velocity ω (rad/s).

    φ̇ = ω_x + (ω_y sin φ + ω_z cos φ) tan θ,  θ̇ = ω_y cos φ − ω_z sin φ,
    ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ: singular at θ = ±90°, far outside the MPC's range.
    """
    wx, wy, wz = body_rates_rad_s
    sr, cr = math.sin(roll_rad), math.cos(roll_rad)
    cp, tp = math.cos(pitch_rad), math.tan(pitch_rad)
    a = wy * sr + wz * cr
    return wx + a * tp, wy * cr - wz * sr, a / cp


def body_rates_from_rpy_rates(roll_rad: float, pitch_rad: float,
                              rpy_rates_rad_s: Sequence[float]) -> tuple[float, float, float]:
    """The body angular velocity ω from ZYX Euler-angle rates (the inverse of
    :func:`rpy_rates_from_body_rates`)."""
    dr, dp, dy = rpy_rates_rad_s
    sr, cr = math.sin(roll_rad), math.cos(roll_rad)
    sp, cp = math.sin(pitch_rad), math.cos(pitch_rad)
    return dr - sp * dy, cr * dp + sr * cp * dy, -sr * dp + cr * cp * dy
