"""Online thrust-gain estimation (paper section IV-A, eq. 11-12; original: aa §6.7).

Owns :class:`ThrustGainEstimator`: the exponential filter of eq. 12 over the per-sample gain of
eq. 11, with the command delay buffer and the clamp of the original, and the runtime mixing-gain
changes the original's missions make (raise it at pick-up, freeze it in contact).

Model (eq. 10, physical convention, world z up, g = (0, 0, -9.81) m/s^2)::

    a_world = kt * u * R e3 + g        so        kt = e3 . (a_body - R^T g) / u       (eq. 11)

where ``a_body = R^T a_world`` is the measured (fused, gravity-free) acceleration in body axes,
R = Rz(yaw) Ry(pitch) Rx(roll), and ``e3 . R^T g = -g cos(roll) cos(pitch)`` (yaw drops out).
The command u is the one sent ``delay_ticks`` ticks before the measurement.

Imports numpy and ``missionlang.estimation.config`` only; must not import the control package,
the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

from missionlang.estimation.config import (
    GRAVITY_M_S2,
    ThrustGainConfig,
    require_finite,
    require_vector3,
)

__all__ = ["ThrustGainEstimator"]


class ThrustGainEstimator:
    """Filtered, clamped thrust gain kt from thrust commands and IMU samples.

    Per tick, call :meth:`update` with the new IMU sample first and then :meth:`record_command`
    with the thrust command sent on that tick (the order the original's connectors use). A
    sample is paired with the oldest command of a FIFO of ``delay_ticks`` commands, i.e. the
    command sent ``delay_ticks`` ticks before it, and only once the FIFO is full (aa §6.7).
    """

    def __init__(self, config: ThrustGainConfig | None = None) -> None:
        self._config = config if config is not None else ThrustGainConfig()
        self._kt = self._config.kt_initial
        self._mixing_gain = self._config.mixing_gain
        self._commands: deque[float] = deque(maxlen=self._config.delay_ticks)
        self._last_sample_s: float | None = None
        self._clock_s: float | None = None  # latest time seen by either call

    # ------------------------------------------------------------------ read-out

    @property
    def config(self) -> ThrustGainConfig:
        return self._config

    @property
    def kt(self) -> float:
        """The filtered thrust gain (m/s^2 per unit of normalised command)."""
        return self._kt

    @property
    def mixing_gain(self) -> float:
        """The lambda of eq. 12 in use now (0 = frozen, 1 = no filtering)."""
        return self._mixing_gain

    @property
    def last_update_s(self) -> float | None:
        """Time of the last IMU sample given to :meth:`update` (None before the first)."""
        return self._last_sample_s

    def thrust_command_for(self, accel_m_s2: float) -> float:
        """The normalised command that gives body-z acceleration ``accel_m_s2`` (u = a / kt)."""
        return require_finite("accel_m_s2", accel_m_s2) / self._kt

    # ------------------------------------------------------------------ the filter

    def record_command(self, t_s: float, thrust_cmd: float) -> None:
        """Store the normalised thrust command sent at ``t_s`` for the delayed comparison."""
        t = self._check_time(t_s)
        self._commands.append(require_finite("thrust_cmd", thrust_cmd))
        self._clock_s = t

    def update(self, t_s: float, roll_rad: float, pitch_rad: float, body_accel_m_s2: Any
               ) -> float:
        """Fold in one IMU sample taken at ``t_s``; return the (possibly unchanged) kt.

        ``body_accel_m_s2`` is the measured acceleration in body axes without gravity (what the
        autopilot reports as body acceleration; zero when hovering). Nothing changes until the
        delay buffer is full, or when the paired command is below ``min_thrust_cmd``.
        """
        t = self._check_time(t_s)
        roll = require_finite("roll_rad", roll_rad)
        pitch = require_finite("pitch_rad", pitch_rad)
        accel = require_vector3("body_accel_m_s2", body_accel_m_s2)
        self._last_sample_s = self._clock_s = t
        if len(self._commands) < self._config.delay_ticks:
            return self._kt
        u0 = self._commands[0]
        if u0 < self._config.min_thrust_cmd:
            return self._kt
        kt_sample = (accel[2] + GRAVITY_M_S2 * math.cos(roll) * math.cos(pitch)) / u0  # eq. 11
        mixed = self._mixing_gain * kt_sample + (1.0 - self._mixing_gain) * self._kt  # eq. 12
        self._kt = float(min(max(mixed, self._config.kt_min), self._config.kt_max))
        return self._kt

    # ------------------------------------------------------------------ runtime changes

    def set_mixing_gain(self, gain: float) -> None:
        """Use ``gain`` as lambda from now on (the original's SetThrustMixingGain, aa §5.2)."""
        gain = require_finite("mixing gain", gain)
        if not 0.0 <= gain <= 1.0:
            raise ValueError(f"mixing gain should be between 0 and 1, got {gain!r}")
        self._mixing_gain = gain

    def use_pickup_mixing_gain(self) -> None:
        """Adapt fast to a new payload: lambda := ``pickup_mixing_gain`` (aa §4.4 PickState)."""
        self._mixing_gain = self._config.pickup_mixing_gain

    def freeze(self) -> None:
        """Hold kt (lambda := 0), so a contact force is not absorbed into the thrust gain
        (aa §4.5 SensorPlaceAction / ZeroThrustMixingGain)."""
        self._mixing_gain = 0.0

    def reset_mixing_gain(self) -> None:
        """Back to the configured lambda (aa §5.2 ResetThrustMixingGain)."""
        self._mixing_gain = self._config.mixing_gain

    def clear_buffer(self) -> None:
        """Forget the stored commands (the original does so whenever a new goal is set)."""
        self._commands.clear()

    def reset(self, kt: float | None = None) -> None:
        """Start over from ``kt`` (default ``kt_initial``) with the configured mixing gain, an
        empty buffer and no time history. ``kt`` outside [kt_min, kt_max] is a ValueError."""
        value = self._config.kt_initial if kt is None else require_finite("kt", kt)
        if not self._config.kt_min <= value <= self._config.kt_max:
            raise ValueError(f"kt {value!r} is outside its range [{self._config.kt_min!r}, "
                             f"{self._config.kt_max!r}]")
        self._kt = value
        self._mixing_gain = self._config.mixing_gain
        self._commands.clear()
        self._last_sample_s = None
        self._clock_s = None

    # ------------------------------------------------------------------ helpers

    def _check_time(self, t_s: float) -> float:
        t = require_finite("t_s", t_s)
        if self._clock_s is not None and t < self._clock_s:
            raise ValueError(f"time went backwards: t_s={t!r} after {self._clock_s!r}")
        return t
