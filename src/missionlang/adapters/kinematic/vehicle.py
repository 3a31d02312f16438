"""The kinematic adapter's vehicle and arm: analytic models stepped at fixed sub-steps.

:class:`Vehicle` is a point mass with an attitude, in one of four modes:

* ``hold``: it stays where it is (an airborne start before the first command, as the sim's
  position loop holds it; the default start);
* ``position`` / ``velocity``: the test double's own autopilot (``position_setpoint``,
  ``velocity_setpoint``, ``yaw_setpoint``): speed toward the setpoint bounded and braking in
  time, acceleration bounded, the tilt that of a multirotor making that acceleration; it
  arms itself to lift off and disarms once it has landed;
* ``rpyt``: the sim's autopilot model. A command acts after the sim's 20 ms delay; roll and
  pitch follow their (35 deg-limited) commands with the sim's second-order response
  (``AttitudeResponse``: K_p 16 /s^2, K_d 8.17 / 7.0 /s, the one the flight behaviors'
  feed-forward inverts); yaw integrates the yaw rate; the thrust ``m_body k_t u`` (u clamped
  to 0-100) acts along the body z axis, so the acceleration is ``R(roll, pitch, yaw) e3
  k_t u m_body / m_total - g + F / m_total`` with ``F`` the scene's contact forces and the
  drag of the steady wind. Pitch is nose down positive: it tilts the thrust towards +x.
  Disarmed there is no thrust. The ground (the gear's height in a sim world, 0 otherwise)
  stops the body centre and holds it still (friction); a disarmed vehicle on it is level.

:class:`Arm`: the joints integrate ``arm_joint_velocity`` (clipped to the sim's 0.7 rad/s)
inside the sim's joint limits, or move toward ``arm_joints`` targets at a bounded rate;
unpowered, they stand still.

Pure Python on floats; nothing here allocates more than a tuple per sub-step.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

from missionlang.adapters.kinematic.config import (
    GRAVITY_M_S2,
    JOINT_MAX_RAD,
    JOINT_MIN_RAD,
    JOINT_SPEED_RAD_S,
    KinematicConfig,
    Platform,
)
from missionlang.control.acceleration import AttitudeResponse

__all__ = ["Arm", "SETPOINT_MODES", "Vehicle", "norm", "rotation_columns", "wrap"]

_LANDED_Z_M = 0.005  # this close above the ground, and slow, the vehicle counts as landed
_ARRIVED_M = 1e-4  # this close to a position setpoint (and slow), the vehicle is on it
_MIN_YAW_RATE = 0.02  # rad/s: the last bit of a turn ends instead of creeping
_LEGACY_G = 9.80665  # the setpoint modes' tilt (as before the rpyt model)
_ATTITUDE = AttitudeResponse()
_MAX_TILT_RAD = math.radians(35.0)  # the sim autopilot's tilt command limit
_THRUST_RANGE = (0.0, 100.0)
_ZERO = (0.0, 0.0, 0.0, 0.0)
SETPOINT_MODES = frozenset({"hold", "position", "velocity"})


class Vehicle:
    """The vehicle's state and its four modes (see the module docstring)."""

    def __init__(self, config: KinematicConfig, platform: Platform) -> None:
        self.config = config
        self.ground_z = platform.ground_z_m
        self.body_mass = platform.body_mass_kg
        self.mass = platform.body_mass_kg + sum(platform.link_masses_kg)
        self._base_mass = self.mass
        self.kt = platform.thrust_gain_m_s2
        self.wind = platform.wind_m_s
        self.drag = platform.drag_kg_s
        c = config
        self.p = [c.start_x_m, c.start_y_m, c.start_z_m]
        self.v = [0.0, 0.0, 0.0]
        self.a = [0.0, 0.0, 0.0]  # the setpoint modes' acceleration (their tilt)
        self.roll, self.pitch, self.yaw = 0.0, 0.0, c.start_yaw_rad  # level, as it holds
        self.roll_rate = self.pitch_rate = 0.0
        landed = platform.landed_at_start
        # A landed start of a sim world waits on the ground with its motors off, as the sim's
        # does; an airborne start, and the kinematic world's start, hold where they are.
        self.mode = "rpyt" if landed and platform.ground_z_m > 0.0 else "hold"
        self.armed = not landed
        self.target = list(self.p)
        self.v_target = [0.0, 0.0, 0.0]
        self.yaw_target = c.start_yaw_rad
        self.cmd = _ZERO  # the command the autopilot acts on
        self._queue: deque[tuple[float, tuple[float, float, float, float]]] = deque()
        self.on_ground = landed

    # ------------------------------------------------------------------ state
    def set_carried(self, kg: float) -> None:
        """What the gripper holds (a package, the sensor payload) adds to the mass."""
        self.mass = self._base_mass + kg

    @property
    def thrust_gain(self) -> float:
        """The true thrust gain of the loaded vehicle (m/s^2 per unit of command)."""
        return self.kt * self.body_mass / self.mass

    def landed(self) -> bool:
        return self.p[2] <= self.ground_z + _LANDED_Z_M and norm(self.v) < 0.01

    def lifting(self) -> bool:
        return ((self.mode == "velocity" and self.v_target[2] > 0)
                or (self.mode == "position" and self.target[2] > self.ground_z + _LANDED_Z_M))

    def published_armed(self) -> bool:
        if self.mode in SETPOINT_MODES:  # the test double's autopilot arms itself
            return self.lifting() or not self.landed()
        return self.armed

    # ------------------------------------------------------------------ commands
    def to_setpoints(self, mode: str) -> None:
        if self.mode == "rpyt":
            self.a = [0.0, 0.0, 0.0]
        self.mode = mode

    def to_rpyt(self) -> None:
        """Hand the vehicle to the autopilot model; until a command comes through the delay,
        it holds the trim for the present attitude (no jolt from a setpoint mode)."""
        if self.mode == "rpyt":
            return
        self.armed = self.published_armed()
        self.roll_rate = self.pitch_rate = 0.0
        up = GRAVITY_M_S2 / max(1e-9, math.cos(self.roll) * math.cos(self.pitch))
        self.cmd = (self.roll, self.pitch, 0.0, up / self.thrust_gain if self.armed else 0.0)
        self._queue.clear()
        self.mode = "rpyt"

    def send(self, t_effective: float, roll: float, pitch: float, yaw_rate: float,
             thrust: float) -> None:
        """An rpyt command that acts from ``t_effective`` (a second one for the same time
        replaces the first)."""
        q = self._queue
        if q and q[-1][0] == t_effective:
            q.pop()
        q.append((t_effective, (roll, pitch, yaw_rate, thrust)))

    def at_rest(self) -> bool:
        """Nothing moves until the next command (so the remaining sub-steps are skipped)."""
        if self.mode == "rpyt":
            return (self.on_ground and not self.armed and not self._queue
                    and self.roll == self.pitch == 0.0 and not any(self.v))
        if any(self.v) or self.yaw != self.yaw_target:
            return False
        if self.mode == "velocity":
            vt = self.v_target
            return not any(vt) or (vt[0] == vt[1] == 0.0 and vt[2] < 0
                                   and self.p[2] == self.ground_z)
        return self.mode == "hold" or self.p == self.target

    # ------------------------------------------------------------------ stepping
    def step(self, s: float, h: float, force: Sequence[float]) -> None:
        """One sub-step of ``h`` starting at time ``s``; ``force`` (N) acts in rpyt mode."""
        if self.mode == "rpyt":
            self._rpyt_step(s, h, force)
        else:  # hold: a position setpoint where it is
            self._setpoint_step(h)

    def _rpyt_step(self, s: float, h: float, force: Sequence[float]) -> None:
        q = self._queue
        while q and q[0][0] <= s + 1e-9:
            self.cmd = q.popleft()[1]
        p, v, m = self.p, self.v, self.mass
        fx, fy, fz = force
        if self.armed:
            roll_c, pitch_c, yaw_rate, u = self.cmd
            roll_c = -_MAX_TILT_RAD if roll_c < -_MAX_TILT_RAD else \
                _MAX_TILT_RAD if roll_c > _MAX_TILT_RAD else roll_c
            pitch_c = -_MAX_TILT_RAD if pitch_c < -_MAX_TILT_RAD else \
                _MAX_TILT_RAD if pitch_c > _MAX_TILT_RAD else pitch_c
            r = _ATTITUDE
            self.roll_rate += (r.kp_roll_per_s2 * (roll_c - self.roll)
                               - r.kd_roll_per_s * self.roll_rate) * h
            self.roll += self.roll_rate * h
            self.pitch_rate += (r.kp_pitch_per_s2 * (pitch_c - self.pitch)
                                - r.kd_pitch_per_s * self.pitch_rate) * h
            self.pitch += self.pitch_rate * h
            self.yaw = wrap(self.yaw + yaw_rate * h)
            u = _THRUST_RANGE[0] if u < _THRUST_RANGE[0] else \
                _THRUST_RANGE[1] if u > _THRUST_RANGE[1] else u
            thrust = self.kt * self.body_mass * u / m
        else:
            thrust = 0.0
        sr, cr = math.sin(self.roll), math.cos(self.roll)
        sp, cp = math.sin(self.pitch), math.cos(self.pitch)
        sy, cy = math.sin(self.yaw), math.cos(self.yaw)
        ax = thrust * (cy * sp * cr + sy * sr) + fx / m
        ay = thrust * (sy * sp * cr - cy * sr) + fy / m
        az = thrust * cp * cr - GRAVITY_M_S2 + fz / m
        v[0] += ax * h
        v[1] += ay * h
        v[2] += az * h
        p[0] += v[0] * h
        p[1] += v[1] * h
        p[2] += v[2] * h
        ground = self.ground_z
        if p[2] <= ground and v[2] <= 0.0:
            # On the gear: the ground holds the body centre up and its friction holds it still.
            p[2] = ground
            v[0] = v[1] = v[2] = 0.0
            self.on_ground = True
            if not self.armed:  # motors off: it stands level on the gear
                self.roll = self.pitch = self.roll_rate = self.pitch_rate = 0.0
        else:
            self.on_ground = False

    def drag_force(self) -> tuple[float, float, float]:
        """The linear drag of the air (the world's steady wind) on the body, N."""
        if not self.drag:
            return (0.0, 0.0, 0.0)
        w, v, c = self.wind, self.v, self.drag
        return (c * (w[0] - v[0]), c * (w[1] - v[1]), c * (w[2] - v[2]))

    def _setpoint_step(self, h: float) -> None:
        c = self.config
        p, v = self.p, self.v
        if self.mode == "velocity":
            desired = _clamp_norm(self.v_target, c.max_speed_m_s)
        else:
            error = [self.target[i] - p[i] for i in range(3)]
            distance = norm(error)
            if distance < _ARRIVED_M and norm(v) <= c.max_accel_m_s2 * h:
                # Close, and slow enough to stop within the acceleration bound: settle on the
                # setpoint exactly (a touch-down ends on the ground, not a millimetre above it).
                p[:] = self.target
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
        if p[2] <= self.ground_z:  # the ground
            p[2] = self.ground_z
            if v[2] < 0.0:
                v[2] = 0.0
                accel[2] = 0.0
        self.a = accel
        yaw_error = wrap(self.yaw_target - self.yaw)
        if yaw_error:
            rate = min(c.max_yaw_rate_rad_s, max(c.yaw_gain_1_s * abs(yaw_error), _MIN_YAW_RATE))
            if abs(yaw_error) <= rate * h:  # arrives within this step
                self.yaw = self.yaw_target
            else:
                self.yaw = wrap(self.yaw + math.copysign(rate * h, yaw_error))
        self.on_ground = p[2] <= self.ground_z
        self.roll, self.pitch = self.setpoint_tilt()

    def rest(self) -> None:
        """Nothing moves (see :meth:`at_rest`): the setpoint modes make no acceleration."""
        if self.mode != "rpyt":
            self.a = [0.0, 0.0, 0.0]
            self.roll, self.pitch = self.setpoint_tilt()

    def setpoint_tilt(self) -> tuple[float, float]:
        """(roll, pitch) of a multirotor making the setpoint modes' acceleration (body frame:
        x forward, z up), which they publish and point the camera with."""
        ax, ay, _ = self.a
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        forward, left = cy * ax + sy * ay, -sy * ax + cy * ay
        return math.atan2(-left, _LEGACY_G), math.atan2(forward, _LEGACY_G)


class Arm:
    """The two joints: ``velocity`` (arm_joint_velocity, arm_cartesian's controller) or
    ``targets`` (arm_joints) mode; the sim's limits and joint speeds."""

    def __init__(self, config: KinematicConfig, start: tuple[float, float]) -> None:
        self.q = [float(start[0]), float(start[1])]
        self.qdot = [0.0, 0.0]
        self.targets = list(self.q)
        self.mode = "velocity"
        self.powered = True
        self.rate = config.arm_joint_rate_rad_s

    def set_velocity(self, qdot: Sequence[float]) -> None:
        self.mode = "velocity"
        self.qdot = [max(-JOINT_SPEED_RAD_S[i], min(JOINT_SPEED_RAD_S[i], float(qdot[i])))
                     for i in range(2)]

    def set_targets(self, targets: Sequence[float]) -> None:
        self.mode = "targets"
        self.targets = [float(targets[0]), float(targets[1])]

    def at_rest(self) -> bool:
        if not self.powered:
            return True
        if self.mode == "targets":
            return self.q == self.targets
        q, qd = self.q, self.qdot
        return all(qd[i] == 0.0 or (qd[i] < 0.0 and q[i] <= JOINT_MIN_RAD[i])
                   or (qd[i] > 0.0 and q[i] >= JOINT_MAX_RAD[i]) for i in range(2))

    def step(self, h: float) -> None:
        if not self.powered:
            return
        q = self.q
        if self.mode == "targets":
            step = self.rate * h
            for i in range(2):
                q[i] += max(-step, min(step, self.targets[i] - q[i]))
            return
        for i in range(2):
            if self.qdot[i]:
                q[i] = max(JOINT_MIN_RAD[i], min(JOINT_MAX_RAD[i], q[i] + self.qdot[i] * h))


def rotation_columns(roll: float, pitch: float, yaw: float
                     ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The body's x and z axes in the mission frame (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    return ((cy * cp, sy * cp, -sp),
            (cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr))


def norm(vec: Sequence[float]) -> float:
    return math.sqrt(sum(c * c for c in vec))


def _clamp_norm(vec: list[float], bound: float) -> list[float]:
    n = norm(vec)
    return [c * bound / n for c in vec] if n > bound else vec


def wrap(angle: float) -> float:
    """An angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
