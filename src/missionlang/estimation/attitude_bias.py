"""Roll/pitch bias estimation (paper section IV-B, eq. 13-14; original: aa §6.7 second bullet).

Owns :class:`AttitudeBiasEstimator`, which compares the roll and pitch the IMU reports with
the roll and pitch of the thrust direction implied by the fused body acceleration, and the
Euler-angle helpers the estimation package shares (:func:`rotation_zyx`,
:func:`roll_pitch_of_direction`).

Conventions: world z up, g = (0, 0, -9.81) m/s^2, R = Rz(yaw) Ry(pitch) Rx(roll) (ZYX, paper
eq. 2). The thrust direction in the yaw-aligned frame is ``n = Rzyx(roll, pitch, 0) a_body -
g`` (eq. 13; the paper's ``+ g`` is the same thing with its inconsistent sign of g). Its roll
and pitch follow eq. 4-5 with yaw 0: ``roll = asin(-n_y / |n|)``, ``pitch = atan2(n_x, n_z)``.
The bias is ``delta = measured - from_acceleration`` (eq. 14), and it is *added* to the roll and
pitch commands before they go to the autopilot (:meth:`AttitudeBiasEstimator.correct`): the
autopilot levels its biased attitude, so asking for ``desired + delta`` gives ``desired``.

Imports numpy and ``missionlang.estimation.config`` only; must not import the control package
(its acceleration module has the forward map of eq. 4-5, written independently), the
interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from missionlang.estimation.config import (
    GRAVITY_M_S2,
    AttitudeBiasConfig,
    require_finite,
    require_vector3,
)

__all__ = ["AttitudeBiasEstimator", "rotation_zyx", "roll_pitch_of_direction"]

# Mine: with less specific force than this (about 0.05 g) the vehicle is close to free fall and
# the thrust direction, hence the accelerometer roll/pitch, is meaningless: skip the sample.
_MIN_SPECIFIC_FORCE_M_S2 = 0.5


def rotation_zyx(roll_rad: float, pitch_rad: float, yaw_rad: float) -> npt.NDArray[np.float64]:
    """R = Rz(yaw) Ry(pitch) Rx(roll): body axes to world axes (paper eq. 2)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def roll_pitch_of_direction(direction: Any) -> tuple[float, float]:
    """Roll and pitch (rad) whose body z axis, at yaw 0, points along ``direction``.

    Inverts ``Rzyx(roll, pitch, 0) e3 = (cos r sin p, -sin r, cos r cos p)``; eq. 4-5 with yaw 0.
    """
    n = require_vector3("direction", direction)
    norm = float(np.linalg.norm(n))
    if norm == 0.0:
        raise ValueError("direction must not be the zero vector")
    roll = math.asin(max(-1.0, min(1.0, -n[1] / norm)))
    pitch = math.atan2(n[0], n[2])  # cos(roll) > 0 divides out of both arguments
    return roll, pitch


class AttitudeBiasEstimator:
    """Filtered, clamped roll and pitch biases (rad) of the IMU's attitude.

    ``update(t, roll, pitch, a_body)`` takes the attitude the IMU reports and the fused body
    acceleration of the same sample (gravity-free, body axes, zero in hover).
    """

    def __init__(self, config: AttitudeBiasConfig | None = None) -> None:
        self._config = config if config is not None else AttitudeBiasConfig()
        self._mixing_gain = self._config.mixing_gain
        self._bias = np.array([self._config.initial_roll_bias_rad,
                               self._config.initial_pitch_bias_rad])
        self._last_t_s: float | None = None

    @property
    def config(self) -> AttitudeBiasConfig:
        return self._config

    @property
    def roll_bias_rad(self) -> float:
        return float(self._bias[0])

    @property
    def pitch_bias_rad(self) -> float:
        return float(self._bias[1])

    @property
    def mixing_gain(self) -> float:
        return self._mixing_gain

    @property
    def last_update_s(self) -> float | None:
        return self._last_t_s

    def update(self, t_s: float, roll_rad: float, pitch_rad: float, body_accel_m_s2: Any
               ) -> tuple[float, float]:
        """Fold in one sample at ``t_s``; return (roll bias, pitch bias) in rad."""
        t = require_finite("t_s", t_s)
        if self._last_t_s is not None and t < self._last_t_s:
            raise ValueError(f"time went backwards: t_s={t!r} after {self._last_t_s!r}")
        roll = require_finite("roll_rad", roll_rad)
        pitch = require_finite("pitch_rad", pitch_rad)
        accel = require_vector3("body_accel_m_s2", body_accel_m_s2)
        self._last_t_s = t
        # eq. 13: the specific force (thrust direction) in the gravity-aligned, yaw-free frame
        thrust_dir = rotation_zyx(roll, pitch, 0.0) @ accel + np.array([0.0, 0.0, GRAVITY_M_S2])
        if float(np.linalg.norm(thrust_dir)) < _MIN_SPECIFIC_FORCE_M_S2:
            return self.roll_bias_rad, self.pitch_bias_rad
        roll_acc, pitch_acc = roll_pitch_of_direction(thrust_dir)
        delta = np.array([roll - roll_acc, pitch - pitch_acc])  # eq. 14
        mixed = (1.0 - self._mixing_gain) * self._bias + self._mixing_gain * delta
        limit = self._config.max_bias_rad
        self._bias = np.clip(mixed, -limit, limit)
        return self.roll_bias_rad, self.pitch_bias_rad

    def correct(self, roll_cmd_rad: float, pitch_cmd_rad: float) -> tuple[float, float]:
        """The roll and pitch to send so the vehicle's *true* attitude is the commanded one:
        command + delta (paper section IV-B; the original sends ``roll - (acc - measured)``)."""
        return (require_finite("roll_cmd_rad", roll_cmd_rad) + self.roll_bias_rad,
                require_finite("pitch_cmd_rad", pitch_cmd_rad) + self.pitch_bias_rad)

    def set_mixing_gain(self, gain: float) -> None:
        """Use ``gain`` from now on; 0 freezes the biases (advisable in contact, when an external
        force tilts the measured acceleration; the original has no such switch)."""
        gain = require_finite("mixing gain", gain)
        if not 0.0 <= gain <= 1.0:
            raise ValueError(f"mixing gain should be between 0 and 1, got {gain!r}")
        self._mixing_gain = gain

    def freeze(self) -> None:
        self._mixing_gain = 0.0

    def reset_mixing_gain(self) -> None:
        self._mixing_gain = self._config.mixing_gain

    def reset(self) -> None:
        """Back to the configured initial biases and mixing gain, with no time history."""
        self._bias = np.array([self._config.initial_roll_bias_rad,
                               self._config.initial_pitch_bias_rad])
        self._mixing_gain = self._config.mixing_gain
        self._last_t_s = None
