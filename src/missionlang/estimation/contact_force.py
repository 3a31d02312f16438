"""Contact-force (acceleration-bias) estimation (paper section IV-C, eq. 15; original: aa §6.8).

Owns :class:`ContactForceEstimator`: the filtered, clamped, resettable external acceleration
(external force divided by mass) in world axes, and its read-out along the heading, which is
the "normal force" the sensor-place mission compares with its thresholds (aa §4.5).

Eq. 15 in the physical convention (world z up, g = (0, 0, -9.81) m/s^2, R = Rz Ry Rx)::

    a_ext = R a_body - kt u R e3 - g

``a_body`` is the measured, gravity-free acceleration in body axes and ``kt u`` the commanded
thrust acceleration ``delay_ticks`` ticks before the sample (a FIFO, as in the original).
``a_ext`` is the acceleration the environment imparts: what the vehicle does minus what its
thrust and gravity explain.

Sign convention (paper section IV-C and Fig. 4, aa §4.5): the normal component is the x of
``a_ext`` in the heading frame ``Rz(-yaw) a_ext``, the vehicle facing the surface. Pressing
against a wall, the wall pushes the vehicle back: negative. A payload stuck to the wall
holding a vehicle that backs away pulls it forward: positive. This is the sign of the force
*on the vehicle*, so it is the sign of eq. 15 as written. Because the mass is folded into kt
(section IV-A), the estimate is an acceleration; multiply by a known mass for newtons.

Imports numpy and ``missionlang.estimation`` (config, attitude_bias for the ZYX rotation)
only; must not import the control package, the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
import numpy.typing as npt

from missionlang.estimation.config import (
    GRAVITY_M_S2,
    ContactForceConfig,
    require_finite,
    require_vector3,
)

__all__ = ["ContactForceEstimator"]

_E3 = np.array([0.0, 0.0, 1.0])


class ContactForceEstimator:
    """Filtered external acceleration (m/s^2, world axes) from eq. 15.

    Per tick, call :meth:`update` with the new IMU sample, then :meth:`record_command` with the
    thrust acceleration ``kt * u`` commanded on that tick. Freeze the thrust-gain estimator
    while in contact (:meth:`ThrustGainEstimator.freeze`), or kt absorbs the force (aa §4.5).
    """

    def __init__(self, config: ContactForceConfig | None = None) -> None:
        self._config = config if config is not None else ContactForceConfig()
        self._estimate: npt.NDArray[np.float64] = np.zeros(3)
        self._commands: deque[float] = deque(maxlen=self._config.delay_ticks)
        self._clock_s: float | None = None
        self._last_sample_s: float | None = None
        self._last_yaw_rad: float | None = None

    # ------------------------------------------------------------------ read-out

    @property
    def config(self) -> ContactForceConfig:
        return self._config

    @property
    def estimate_world_m_s2(self) -> npt.NDArray[np.float64]:
        """The filtered external acceleration in world axes (a copy)."""
        return np.array(self._estimate, dtype=np.float64)

    @property
    def last_update_s(self) -> float | None:
        return self._last_sample_s

    def in_heading_frame(self, yaw_rad: float | None = None) -> npt.NDArray[np.float64]:
        """The estimate in the gravity-aligned frame turned by ``yaw_rad`` (default: the yaw of
        the last sample): x forward, y left, z up."""
        yaw = self._yaw(yaw_rad)
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = self._estimate
        return np.array([c * x + s * y, -s * x + c * y, z])

    def normal_m_s2(self, yaw_rad: float | None = None) -> float:
        """The heading-frame x component: negative when pushing against the surface ahead,
        positive when it pulls the vehicle (see the module docstring)."""
        return float(self.in_heading_frame(yaw_rad)[0])

    def along(self, direction: Any) -> float:
        """The estimate's component along a world-axes ``direction`` (normalised here)."""
        d = require_vector3("direction", direction)
        norm = float(np.linalg.norm(d))
        if norm == 0.0:
            raise ValueError("direction must not be the zero vector")
        return float(self._estimate @ d) / norm

    # ------------------------------------------------------------------ the filter

    def record_command(self, t_s: float, thrust_accel_m_s2: float) -> None:
        """Store the commanded thrust acceleration ``kt * u`` (m/s^2) sent at ``t_s``."""
        t = self._check_time(t_s)
        self._commands.append(require_finite("thrust_accel_m_s2", thrust_accel_m_s2))
        self._clock_s = t

    def update(self, t_s: float, roll_rad: float, pitch_rad: float, yaw_rad: float,
               body_accel_m_s2: Any) -> npt.NDArray[np.float64]:
        """Fold in one IMU sample at ``t_s``; return the filtered world-axes estimate.

        Nothing changes until the delay buffer is full (aa §6.8).
        """
        t = self._check_time(t_s)
        roll = require_finite("roll_rad", roll_rad)
        pitch = require_finite("pitch_rad", pitch_rad)
        yaw = require_finite("yaw_rad", yaw_rad)
        accel = require_vector3("body_accel_m_s2", body_accel_m_s2)
        self._last_sample_s = self._clock_s = t
        self._last_yaw_rad = yaw
        if len(self._commands) < self._config.delay_ticks:
            return self.estimate_world_m_s2
        thrust_accel = self._commands[0]
        # eq. 15: R a_b - kt u R e3 - g, with g = -GRAVITY_M_S2 e3, R = Rz(yaw) Ry(pitch)
        # Rx(roll), written out on scalars (it runs every tick; numpy on 3-vectors costs more
        # in call overhead than the arithmetic).
        sr, cr = math.sin(roll), math.cos(roll)
        sp, cp = math.sin(pitch), math.cos(pitch)
        sy, cy = math.sin(yaw), math.cos(yaw)
        bx, by, bz = float(accel[0]), float(accel[1]), float(accel[2]) - thrust_accel
        sample = (
            cy * cp * bx + (cy * sp * sr - sy * cr) * by + (cy * sp * cr + sy * sr) * bz,
            sy * cp * bx + (sy * sp * sr + cy * cr) * by + (sy * sp * cr - cy * sr) * bz,
            -sp * bx + cp * sr * by + cp * cr * bz + GRAVITY_M_S2)
        gain, limit = self._config.mixing_gain, self._config.max_bias_m_s2
        old = self._estimate
        self._estimate = np.array([min(max(float(old[i]) + gain * (sample[i] - float(old[i])),
                                           -limit), limit) for i in range(3)])
        return self.estimate_world_m_s2

    def reset(self) -> None:
        """Estimate back to zero, buffer emptied (aa §6.8 ``reset()``), time history dropped;
        the missions do this on entering each contact state (aa §4.5)."""
        self._estimate = np.zeros(3)
        self._commands.clear()
        self._clock_s = None
        self._last_sample_s = None
        self._last_yaw_rad = None

    # ------------------------------------------------------------------ helpers

    def _check_time(self, t_s: float) -> float:
        t = require_finite("t_s", t_s)
        if self._clock_s is not None and t < self._clock_s:
            raise ValueError(f"time went backwards: t_s={t!r} after {self._clock_s!r}")
        return t

    def _yaw(self, yaw_rad: float | None) -> float:
        if yaw_rad is not None:
            return require_finite("yaw_rad", yaw_rad)
        if self._last_yaw_rad is None:
            raise ValueError("no sample yet: pass yaw_rad to read the estimate in a heading frame")
        return self._last_yaw_rad
