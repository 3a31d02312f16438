"""Gains, limits and trajectory settings of the control layer, as typed frozen dataclasses.

Owns the default numbers of the acceleration-based controller (paper section III-A), the
rest-to-rest references and the poking grasp (section III-C). Every default cites where it
comes from in ../shared/reference/aerial_autonomy.md ("aa §7.2, key" = section 7.2 of that file,
the original's field name); where the reference gives no value the comment says so and why ours
was chosen. The deployed values of the original's Matrice configuration (aa §7.2,
``matrice_pick_place_alvar_pointgrey_config.pbtxt``) are preferred over the code defaults of
aa §6, which are placeholder-soft (position gain 0.1, acceleration limit 0.5 m/s²) and were never
flown.

Invalid settings raise ``ValueError`` naming the field, when the object is built, so a bad
configuration fails before the first control tick. Imports only the standard library; must not
import numpy, the rest of missionlang.control, the estimators, the interpreter or the CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "AccelerationControllerConfig",
    "PokeConfig",
    "TrajectoryConfig",
    "GRAVITY_M_S2",
    "MAX_AVERAGE_SPEED_M_S",
    "MIN_DURATION_FLOOR_S",
]

GRAVITY_M_S2 = 9.81
"""Magnitude of gravity; the paper (eq. 2) and the original (aa §6 notation) both use 9.81."""

MIN_DURATION_FLOOR_S = 0.01
"""The original's polynomial reference requires ``min_tf > 0.01`` (aa §6.6)."""

MAX_AVERAGE_SPEED_M_S = 2.0
"""The original's polynomial reference requires ``max_velocity < 2`` (aa §6.6); the same bound
as ``max_goal_velocity`` 2.0 of UAVSystemConfig (aa §7.1)."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _positive(name: str, value: float) -> None:
    _require(math.isfinite(value) and value > 0, f"{name} must be positive and finite, "
             f"got {value!r}")


@dataclass(frozen=True)
class AccelerationControllerConfig:
    """Gains and limits of :class:`missionlang.control.acceleration.AccelerationController`.

    The feedback is a_fb = Kp e_p + Kd e_v (paper eq. 1) with diagonal Kp = (kp_xy, kp_xy, kp_z)
    and Kd = (kd_xy, kd_xy, kd_z), as in the original's reference controller (aa §6.4), which
    takes Kp from the position-controller config and Kd from the velocity-controller config.
    """

    # aa §7.2, RPYT position controller "gains 2.0" (position_gain); code default 0.1 (aa §6.1).
    position_gain_xy_per_s2: float = 2.0
    # aa §7.2, RPYT position controller "z 1.0" (z_gain).
    position_gain_z_per_s2: float = 1.0
    # aa §7.2, RPYT velocity controller kp_xy 5; aa §6.4 uses kp_xy as the xy velocity gain.
    velocity_gain_xy_per_s: float = 5.0
    # aa §7.2, RPYT velocity controller kp_z 7; aa §6.4 uses kp_z as the z velocity gain.
    velocity_gain_z_per_s: float = 7.0
    # aa §7.2, RPYT position controller "yaw 0.8" (yaw_gain): k_psi of eq. 6.
    yaw_gain_per_s: float = 0.8
    # aa §7.2, RPYT position controller "yaw rate 3.14" (max_yaw_rate).
    max_yaw_rate_rad_s: float = 3.14
    # aa §7.2, RPYT velocity controller max_acc_norm 1.0: the norm limit of a_fb (aa §6.4);
    # the feed-forward a_r is added after the limit, so a fast reference is not slowed down.
    max_feedback_acc_m_s2: float = 1.0
    # Not given by the reference: the original's max_rp is 1.57 rad (aa §6.2), i.e. no limit,
    # and the Matrice file sets none. 30 deg is the tilt the original's joystick mode maps to
    # full stick (ManualRPYT, ±pi/6, aa §6.10), keeps eq. 4-5 far from their singularity at
    # 90 deg (the paper: "the maneuver is limited to avoid any singularities") and is the range
    # the round-trip test covers.
    max_tilt_rad: float = math.pi / 6
    # aa §7.2, RPYT velocity controller "thrust 10-100" (min_thrust); code default 10 (aa §6.2).
    min_thrust_normalised: float = 10.0
    # aa §7.2, RPYT velocity controller "thrust 10-100" (max_thrust); code default 80 (aa §6.2).
    max_thrust_normalised: float = 100.0
    # aa §7.2, RPYT velocity controller kt 0.21: k_t of eq. 10, m/s² per unit of normalised
    # command. Only the starting value: the thrust-gain estimate replaces it on every call
    # (VehicleState.thrust_gain_m_s2), as the original's connectors do (aa §6.2).
    thrust_gain_m_s2: float = 0.21

    def __post_init__(self) -> None:
        for name in ("position_gain_xy_per_s2", "position_gain_z_per_s2",
                     "velocity_gain_xy_per_s", "velocity_gain_z_per_s", "yaw_gain_per_s",
                     "max_yaw_rate_rad_s", "max_feedback_acc_m_s2", "thrust_gain_m_s2"):
            _positive(name, getattr(self, name))
        _require(0 < self.max_tilt_rad < math.pi / 2,
                 f"max_tilt_rad must be in (0, pi/2) so that roll and pitch stay defined, "
                 f"got {self.max_tilt_rad!r}")
        _require(0 <= self.min_thrust_normalised < self.max_thrust_normalised
                 and math.isfinite(self.max_thrust_normalised),
                 "the normalised thrust range must satisfy 0 <= min < max, got "
                 f"[{self.min_thrust_normalised!r}, {self.max_thrust_normalised!r}]")


@dataclass(frozen=True)
class TrajectoryConfig:
    """Duration rule of the rest-to-rest references: T = max(distance / speed, min duration)
    (aa §6.6). The speed is the *average* speed: the degree-9 profile peaks at 630/256 ≈ 2.46
    times it (aa §6.6)."""

    # aa §7.2, pick-place top-level polynomial {max_vel 0.3, min_tf 4} (max_velocity); the
    # Matrice visual-servoing polynomial uses the same 0.3 m/s.
    average_speed_m_s: float = 0.3
    # aa §7.2, pick-place top-level polynomial {max_vel 0.3, min_tf 4} (min_tf).
    min_duration_s: float = 4.0

    def __post_init__(self) -> None:
        _require(0 < self.average_speed_m_s < MAX_AVERAGE_SPEED_M_S,
                 f"average_speed_m_s must be in (0, {MAX_AVERAGE_SPEED_M_S}) as in the "
                 f"original, got {self.average_speed_m_s!r}")
        _require(math.isfinite(self.min_duration_s) and self.min_duration_s > MIN_DURATION_FLOOR_S,
                 f"min_duration_s must exceed {MIN_DURATION_FLOOR_S} s as in the original, "
                 f"got {self.min_duration_s!r}")


@dataclass(frozen=True)
class PokeConfig:
    """Waveform settings of the poking grasp (paper section III-C; see
    :mod:`missionlang.control.poke`).

    ``frequency_hz`` is the number of pokes per second. The original writes its poke as
    a·sin⁴(2πν τ) (aa §6.6); sin⁴ repeats every half period of its sine, so it pokes at 2ν:
    an original ν converts to ``frequency_hz = 2 ν``.
    """

    # aa §7.2, Matrice visual-servoing polynomial "noise forward 0.07" (m); code default 0.05
    # (aa §6.6).
    amplitude_m: float = 0.07
    # aa §7.2, Matrice "noise forward ... at 0.1 Hz", which is ν of the original's sin⁴(2πν τ):
    # one poke every 5 s, i.e. 0.2 pokes per second (code default ν 0.25 Hz, aa §6.6).
    frequency_hz: float = 0.2

    def __post_init__(self) -> None:
        _require(math.isfinite(self.amplitude_m) and self.amplitude_m >= 0,
                 f"amplitude_m must be non-negative and finite, got {self.amplitude_m!r}")
        _positive("frequency_hz", self.frequency_hz)
