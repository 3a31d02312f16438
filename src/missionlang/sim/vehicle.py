"""The simulated vehicle: a planar (x–z) quadrotor as a pymunk body, flown through an autopilot
model that takes the paper's roll / pitch / yaw-rate / normalised-thrust commands (issue 5,
item 2; docs/vehicle.md writes out every equation and cites every number).

Owns :class:`Vehicle` (the body, its collision box, the autopilot, the battery and the IMU),
its configuration dataclasses (:class:`VehicleConfig`, :class:`BatteryConfig`,
:class:`ImuConfig`) and the :class:`ImuSample` it reports. Conventions are the control
layer's (world z up, ZYX Euler angles): the pymunk plane's axes are world x and world z, pitch
θ is the planar rotation (pymunk's counter-clockwise angle is −θ, so a positive pitch tilts
the thrust towards +x), roll and yaw are carried as state for the 3D controller math and do
not move the planar physics.

The physics is pymunk's: the autopilot only applies a thrust force along the body axis and an
attitude torque each physics step, so contacts, constraints (an arm, an attached package) and
external pushes change the motion through pymunk, and the IMU, which differentiates the body's
velocity over each step, feels them. Everything is deterministic: fixed steps, a seeded IMU
bias and noise drawn from (seed, step index), no wall clock.

Imports the standard library, numpy, pymunk and :mod:`missionlang.control.mpc_model` (for
:class:`QuadModelParams`, the attitude gains the MPC predicts with); must not import the
interpreter, the runner, the adapters, the CLI or cv2.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pymunk

from missionlang.control.mpc_model import QuadModelParams
from missionlang.sim import _body_access as _ba

__all__ = [
    "GRAVITY_M_S2",
    "IMU_NOISE_BLOCK_STEPS",
    "SIGNAL_NAMES",
    "BatteryConfig",
    "ExternalForce",
    "ImuConfig",
    "ImuSample",
    "RPYTInput",
    "Vehicle",
    "VehicleConfig",
]

GRAVITY_M_S2 = 9.81  # the paper's eq. 2 and the control layer (control/config.py)

#: The :data:`missionlang.signals.STANDARD_SIGNALS` names :meth:`Vehicle.signals` provides.
SIGNAL_NAMES: tuple[str, ...] = (
    "pose.x", "pose.y", "pose.z", "pose.roll", "pose.pitch", "pose.yaw",
    "velocity.x", "velocity.y", "velocity.z", "speed",
    "battery.percent", "battery.voltage", "autopilot.sdk_mode", "autopilot.armed",
)

_DEG = math.pi / 180.0
# The pilot's hold in manual mode (mine; docs/vehicle.md): a human's slow loop, not the
# autopilot's. Brake: horizontal speed decays with a 1 s time constant. Height: a PID with
# ω_n = 2 rad/s, ζ ≈ 0.9, and an integral that trims for a carried payload (a 0.3 kg one
# makes the vehicle sink about 20 cm, won back in about 5 s: tests/test_vehicle.py).
PILOT_BRAKE_PER_S = 1.0
PILOT_KP_Z_PER_S2 = 4.0
PILOT_KD_Z_PER_S = 3.5
PILOT_KI_Z_PER_S3 = 2.0
PILOT_MAX_ACCEL_M_S2 = 3.0

#: The IMU's noise comes in blocks of this many physics steps: the nine standard normals of
#: step k are row k mod B of ``default_rng([seed, 3, k // B]).standard_normal((B, 9))``. A
#: generator seeded for each sample (``[seed, 1, k]``, as before) cost 9 µs a sample, most of
#: it seeding; a block of 1 s at 1 kHz costs 60-95 µs once, about 2 µs a sample read at 50 Hz.
IMU_NOISE_BLOCK_STEPS = 1000
_IMU_NOISE_WORD = 3


def _stream(*words: int) -> np.random.Generator:
    """``numpy.random.default_rng([w0, w1, ...])``, the same stream, made a quarter faster
    (it is made once per IMU sample): a uint32 array is one word per entry, as each int below
    2³² is in a list, and skips the list's per-item conversion."""
    if max(words) < 2**32 and min(words) >= 0:
        return np.random.default_rng(np.array(words, dtype=np.uint32))
    return np.random.default_rng(list(words))


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{name} must be non-negative and finite, got {value!r}")


#: ``external_force(step_index, vx, vz) -> (fx, fz)``: see :attr:`Vehicle.external_force`.
ExternalForce = Callable[[int, float, float], tuple[float, float]]


class RPYTInput(Protocol):
    """What :meth:`Vehicle.command` reads: the fields of
    :class:`missionlang.control.acceleration.RPYTCommand` the autopilot receives."""

    @property
    def roll_rad(self) -> float: ...

    @property
    def pitch_rad(self) -> float: ...

    @property
    def yaw_rate_rad_s(self) -> float: ...

    @property
    def thrust_normalised(self) -> float: ...


@dataclass(frozen=True)
class BatteryConfig:
    """A battery pack: linear open-circuit voltage in the state of charge, an internal
    resistance for the sag under load, and a current proportional to the thrust.

    Defaults are a DJI TB47D-class 6S lithium-polymer pack (the Matrice 100's; the reference
    gives no battery numbers, so these are typical values, docs/vehicle.md).
    """

    capacity_ah: float = 4.5  # TB47D-class pack, 4500 mAh (typical, not in the reference)
    cells: int = 6  # 6S pack (22.2 V nominal), as the Matrice 100 uses
    cell_full_v: float = 4.2  # LiPo cell at 100 % charge
    cell_empty_v: float = 3.5  # LiPo cell at the 0 % the pack reports (not fully flat)
    internal_resistance_ohm: float = 0.05  # pack sag: ~0.6 V at the ~12 A hover current
    # A/N. ~12 A hover current (≈ 290 W, ~20 min on 4.5 Ah) at the default 2.9 kg weight
    # (28.4 N): 12 / 28.4 ≈ 0.42 A per newton of thrust.
    current_per_thrust_a_n: float = 0.42
    idle_current_a: float = 0.5  # flight controller, computer and camera (mine)
    initial_percent: float = 100.0

    def __post_init__(self) -> None:
        _positive("capacity_ah", self.capacity_ah)
        if isinstance(self.cells, bool) or not isinstance(self.cells, int) or self.cells < 1:
            raise ValueError(f"cells must be a positive int, got {self.cells!r}")
        _positive("cell_empty_v", self.cell_empty_v)
        if not self.cell_full_v > self.cell_empty_v:
            raise ValueError(f"cell_full_v ({self.cell_full_v!r}) must exceed cell_empty_v "
                             f"({self.cell_empty_v!r})")
        for name in ("internal_resistance_ohm", "current_per_thrust_a_n", "idle_current_a"):
            _non_negative(name, getattr(self, name))
        if not 0.0 <= self.initial_percent <= 100.0:
            raise ValueError(f"initial_percent must be in [0, 100], got {self.initial_percent!r}")

    @property
    def full_voltage_v(self) -> float:
        """Open-circuit pack voltage at 100 %."""
        return self.cells * self.cell_full_v

    def open_circuit_voltage_v(self, fraction: float) -> float:
        """Open-circuit pack voltage at state of charge ``fraction`` (0-1)."""
        return self.cells * (self.cell_empty_v + (self.cell_full_v - self.cell_empty_v)
                             * fraction)


@dataclass(frozen=True)
class ImuConfig:
    """IMU noise and bias. ``attitude_bias_rad`` None draws the fixed roll and pitch bias from
    the seed: each of magnitude uniform in ``bias_magnitude_range_rad`` (about the paper's
    0.5°, aa §6.7 estimates it) with a random sign."""

    accel_noise_std_m_s2: float = 0.05  # MEMS accelerometer, per sample (mine)
    attitude_noise_std_rad: float = 0.001  # ≈ 0.06°, the autopilot's fused attitude (mine)
    gyro_noise_std_rad_s: float = 0.005  # per sample (mine)
    attitude_bias_rad: tuple[float, float] | None = None  # (roll, pitch); None: from the seed
    bias_magnitude_range_rad: tuple[float, float] = (0.4 * _DEG, 0.6 * _DEG)

    def __post_init__(self) -> None:
        for name in ("accel_noise_std_m_s2", "attitude_noise_std_rad", "gyro_noise_std_rad_s"):
            _non_negative(name, getattr(self, name))
        if self.attitude_bias_rad is not None:
            if len(self.attitude_bias_rad) != 2:
                raise ValueError(f"attitude_bias_rad must be (roll, pitch), got "
                                 f"{self.attitude_bias_rad!r}")
            for value in self.attitude_bias_rad:
                _finite("attitude_bias_rad", value)
        low, high = self.bias_magnitude_range_rad
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
            raise ValueError(f"bias_magnitude_range_rad must be 0 <= low <= high, got "
                             f"{self.bias_magnitude_range_rad!r}")


@dataclass(frozen=True)
class VehicleConfig:
    """The vehicle and its autopilot. docs/vehicle.md justifies each default."""

    # kg: a Matrice 100 (≈ 2.4 kg with one battery, DJI's figure) plus the 2-DoF arm, the
    # Flea3 camera and the NUC of the paper's section V: ≈ 2.9 kg (mine, not in the paper).
    # The paper's payload limit (500 g, section VI-A) is the other side of this budget.
    mass_kg: float = 2.9
    # m: the collision box, the Matrice 100's 650 mm wheelbase and ~15 cm body height.
    size_m: tuple[float, float] = (0.65, 0.15)
    # kg·m²: None is the uniform box, m (w² + h²) / 12 = 0.108 for the defaults.
    moment_kg_m2: float | None = None
    # m/s² per unit of normalised command at the nominal voltage: aa §7.2, the Matrice
    # deployment's thrust-gain estimate starts at kt 0.18 (hover command 9.81 / 0.18 ≈ 54.5,
    # inside the MPC connector's 40-80 thrust clamp of aa §7.1).
    kt_nominal_m_s2: float = 0.18
    # V at which kt = kt_nominal; None: the battery's full open-circuit voltage. Thrust at a
    # fixed command grows with the motor speed squared, and the speed with the voltage:
    # kt = kt_nominal (V / V_nominal)² (docs/vehicle.md).
    kt_nominal_voltage_v: float | None = None
    # The autopilot's normalised thrust range (paper section IV-A: "between 0 and 100").
    thrust_range: tuple[float, float] = (0.0, 100.0)
    # Command delay in physics steps: 20 ms at 1 kHz, the original simulator's delay in its
    # tests (aa §9.3 delay_send_time 0.02; its default and the Matrice estimator's buffer of
    # 10 × 20 ms ticks are 0.2 s, aa §7.2).
    command_delay_steps: int = 20
    # Second-order attitude response: the MPC's model (aa §6.9, mpc_model.QuadModelParams).
    attitude: QuadModelParams = field(default_factory=QuadModelParams)
    # rad: the autopilot's tilt command limit (mine: 35°, a DJI-class limit, above the
    # controller's π/6, control/config.py, so it does not bind in normal flight).
    max_tilt_command_rad: float = 35.0 * _DEG
    physics_rate_hz: float = 1000.0  # issue 5 item 7: 1 kHz by default
    start_position_m: tuple[float, float] = (0.0, 1.0)  # (x, z)
    start_pitch_rad: float = 0.0
    start_yaw_rad: float = 0.0
    armed_at_start: bool = True
    # s: the time constant of the autopilot's pitch disturbance observer (mine). The
    # original's attitude model is the PD pair above (aa §6.9), whose steady error under a
    # constant torque is τ / (I kp): the arm stretched forward with a 90 g payload
    # (≈ 0.7 N·m) would hold the vehicle 29° off its command. Flight autopilots reject such
    # torques; this one compares the pitch acceleration each step gave with the one it asked
    # for, low-passes the difference and subtracts it, so the response to commands stays
    # the PD model the MPC predicts with. 0 turns it off.
    attitude_observer_time_s: float = 0.02
    # rad/s²: the largest disturbance it cancels (mine: 30 rad/s², 2.7 N·m on the default
    # vehicle, about four times the stretched arm's torque with the payload).
    attitude_disturbance_limit_rad_s2: float = 30.0
    sdk_mode_at_start: bool = True
    friction: float = 0.8  # the collision box against the world's surfaces (mine)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)

    def __post_init__(self) -> None:
        _positive("mass_kg", self.mass_kg)
        if len(self.size_m) != 2:
            raise ValueError(f"size_m must be (width, height), got {self.size_m!r}")
        for value in self.size_m:
            _positive("size_m", value)
        if self.moment_kg_m2 is not None:
            _positive("moment_kg_m2", self.moment_kg_m2)
        _positive("kt_nominal_m_s2", self.kt_nominal_m_s2)
        if self.kt_nominal_voltage_v is not None:
            _positive("kt_nominal_voltage_v", self.kt_nominal_voltage_v)
        low, high = self.thrust_range
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high):
            raise ValueError(f"thrust_range must be 0 <= low < high, got {self.thrust_range!r}")
        delay = self.command_delay_steps
        if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
            raise ValueError(f"command_delay_steps must be an int >= 0, got {delay!r}")
        if not 0.0 < self.max_tilt_command_rad < math.pi / 2:
            raise ValueError(f"max_tilt_command_rad must be in (0, pi/2), got "
                             f"{self.max_tilt_command_rad!r}")
        _positive("physics_rate_hz", self.physics_rate_hz)
        for value in (*self.start_position_m, self.start_pitch_rad, self.start_yaw_rad):
            _finite("start pose", value)
        _non_negative("friction", self.friction)
        _non_negative("attitude_observer_time_s", self.attitude_observer_time_s)
        _non_negative("attitude_disturbance_limit_rad_s2",
                      self.attitude_disturbance_limit_rad_s2)

    @property
    def dt_s(self) -> float:
        """The physics step."""
        return 1.0 / self.physics_rate_hz

    @property
    def moment(self) -> float:
        """The moment of inertia about the planar axis (kg·m²)."""
        if self.moment_kg_m2 is not None:
            return self.moment_kg_m2
        width, height = self.size_m
        return self.mass_kg * (width * width + height * height) / 12.0

    @property
    def nominal_voltage_v(self) -> float:
        if self.kt_nominal_voltage_v is not None:
            return self.kt_nominal_voltage_v
        return self.battery.full_voltage_v


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU read-out. ``specific_force_m_s2`` is what an accelerometer measures, (a − g) in
    body axes (x forward, y left, z up; +9.81 on z in hover); ``body_accel_m_s2`` is the same
    without gravity, R^T a (the autopilot's "linear acceleration", what the thrust-gain and
    contact-force estimators take). Attitude includes the fixed bias and the noise."""

    t_s: float
    specific_force_m_s2: tuple[float, float, float]
    body_accel_m_s2: tuple[float, float, float]
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    angular_velocity_rad_s: tuple[float, float, float]


@dataclass(slots=True)
class _Command:
    roll_rad: float
    pitch_rad: float
    yaw_rate_rad_s: float
    thrust_normalised: float


@dataclass(frozen=True, slots=True)
class _StepConstants:
    """The numbers :meth:`Vehicle.before_physics_step` reads every step, taken out of the
    (frozen) :class:`VehicleConfig` once: the per-step path runs 1000 times a simulated second,
    and the nested attribute and property look-ups (``cfg.attitude.kp_rpy_per_s2``,
    ``cfg.moment``, ``cfg.nominal_voltage_v``, ``battery.open_circuit_voltage_v()``) cost as
    much as the arithmetic. Each value is the one those expressions give, so the step computes
    the same bits."""

    config: VehicleConfig  # the config these were taken from
    gains: tuple[float, float, float, float, float, float]  # kp r, p, y; kd r, p, y
    tilt_rad: float
    thrust_low: float
    thrust_high: float
    mass_kg: float
    moment_kg_m2: float
    kt_nominal_m_s2: float
    nominal_voltage_v: float
    delay_steps: int
    # Battery: idle and per-newton current, 3600 × capacity, cells, the cell's empty voltage,
    # its full − empty span, the internal resistance.
    battery: tuple[float, float, float, int, float, float, float]

    @classmethod
    def of(cls, cfg: VehicleConfig) -> _StepConstants:
        bat = cfg.battery
        return cls(
            cfg, (*cfg.attitude.kp_rpy_per_s2, *cfg.attitude.kd_rpy_per_s),
            cfg.max_tilt_command_rad, cfg.thrust_range[0], cfg.thrust_range[1], cfg.mass_kg,
            cfg.moment, cfg.kt_nominal_m_s2, cfg.nominal_voltage_v, cfg.command_delay_steps,
            (bat.idle_current_a, bat.current_per_thrust_a_n, 3600.0 * bat.capacity_ah,
             bat.cells, bat.cell_empty_v, bat.cell_full_v - bat.cell_empty_v,
             bat.internal_resistance_ohm))


class Vehicle:
    """A planar quadrotor in a pymunk space, with its autopilot, battery and IMU.

    The space is the caller's (a new one with gravity (0, −9.81) if none is given); the world
    builder may add the table, shelf and wall to it. Exactly one owner steps the space: either
    :meth:`step_to` here (a vehicle alone, or a world whose other bodies need no per-step
    hook), or a world loop that calls :meth:`before_physics_step`, ``space.step(dt_s)`` and
    :meth:`after_physics_step` itself.
    """

    def __init__(self, config: VehicleConfig | None = None, *, seed: int = 0,
                 space: pymunk.Space | None = None) -> None:
        self.config = config if config is not None else VehicleConfig()
        cfg = self.config
        self.seed = int(seed)
        self.dt_s = cfg.dt_s
        if space is None:
            space = pymunk.Space()
            space.gravity = (0.0, -GRAVITY_M_S2)
        self.space = space
        self.body = pymunk.Body(cfg.mass_kg, cfg.moment)
        self.body.position = cfg.start_position_m
        self.body.angle = -cfg.start_pitch_rad
        width, height = cfg.size_m
        self.shape = pymunk.Poly.create_box(self.body, (width, height))
        self.shape.friction = cfg.friction
        space.add(self.body, self.shape)
        self._handle = _ba.handle(self.body)  # for the per-step reads and writes

        self._step_index = 0
        tau = cfg.attitude_observer_time_s
        self._observer_gain = self.dt_s / (tau + self.dt_s) if tau > 0.0 else 0.0
        self._disturbance_limit = cfg.attitude_disturbance_limit_rad_s2
        self._pitch_disturbance = 0.0  # rad/s², the observer's estimate
        self._pitch_acc_applied = 0.0  # the pitch acceleration the last step's torque asked
        self._pitch_rate_before = 0.0  # the pitch rate at the start of the last step
        self._inv_dt = 1.0 / self.dt_s
        self._constants = _StepConstants.of(cfg)
        self.armed = cfg.armed_at_start
        self.sdk_mode = cfg.sdk_mode_at_start
        self._pilot_hold_z_m = float(cfg.start_position_m[1])  # the height the pilot holds
        self._pilot_integral_m_s = 0.0
        # Battery.
        self._charge_fraction = cfg.battery.initial_percent / 100.0
        self._current_a = 0.0
        self._voltage_v = cfg.battery.open_circuit_voltage_v(self._charge_fraction)
        self._thrust_n = 0.0
        # The latest SDK command. Until the first one arrives (and in the delay FIFO at the
        # start) it is the pilot's hold command (at rest: level, hover thrust): the vehicle
        # starts hovering.
        hold = self._hold_command()
        self._sdk_command: _Command | None = hold
        self._fifo: deque[_Command] = deque([hold] * cfg.command_delay_steps)
        self._applied = hold
        # Roll and yaw: carried states of the same second-order model (pitch is pymunk's).
        self._roll_rad = 0.0
        self._roll_rate_rad_s = 0.0
        self._yaw_rad = cfg.start_yaw_rad
        self._yaw_rate_rad_s = 0.0
        self._yaw_command_rad = cfg.start_yaw_rad
        # The body velocity before and after the last physics step; the world-frame
        # acceleration of that step (for the IMU) is their difference over dt, worked out
        # when it is read (:attr:`_accel_world_m_s2`). The velocity after the step is read
        # then too (None until): nothing touches the body between a step and the next one,
        # and the IMU is read once per mission tick, not once per physics step.
        self._velocity_before: tuple[float, float] = (0.0, 0.0)
        self._velocity_after: tuple[float, float] | None = (0.0, 0.0)
        # IMU bias: fixed per seed.
        if cfg.imu.attitude_bias_rad is not None:
            self.attitude_bias_rad: tuple[float, float] = (
                float(cfg.imu.attitude_bias_rad[0]), float(cfg.imu.attitude_bias_rad[1]))
        else:
            rng = np.random.default_rng([self.seed, 0])
            low, high = cfg.imu.bias_magnitude_range_rad
            magnitudes = rng.uniform(low, high, size=2)
            signs = rng.choice([-1.0, 1.0], size=2)
            self.attitude_bias_rad = (float(magnitudes[0] * signs[0]),
                                      float(magnitudes[1] * signs[1]))
        self._imu_cache: ImuSample | None = None
        self._noise_block = -1  # the block of IMU noise in self._noise
        self._noise = np.zeros((0, 9))
        #: An optional force on the body's centre of mass for each physics step, such as air
        #: drag: called by :meth:`before_physics_step` as ``external_force(step_index, vx,
        #: vz)`` with the body velocity at the start of the step (which it reads anyway) and
        #: returning the world-frame (x, z) force in N, applied together with the thrust in
        #: one pymunk call. A world loop that would otherwise read the velocity, the position
        #: and apply the force itself every step saves about 2 µs a step (docs/vehicle.md).
        self.external_force: ExternalForce | None = None

    # ------------------------------------------------------------------ commands

    def command(self, cmd: RPYTInput) -> None:
        """Send an SDK roll / pitch / yaw-rate / normalised-thrust command (an
        :class:`~missionlang.control.acceleration.RPYTCommand`). It enters the delay FIFO at
        the next physics step; in manual mode the autopilot ignores it."""
        self._sdk_command = _Command(_finite("roll_rad", cmd.roll_rad),
                                     _finite("pitch_rad", cmd.pitch_rad),
                                     _finite("yaw_rate_rad_s", cmd.yaw_rate_rad_s),
                                     _finite("thrust_normalised", cmd.thrust_normalised))

    def set_sdk_mode(self, sdk_mode: bool) -> None:
        """The pilot's switch: True hands control to the onboard computer; False is manual,
        where the pilot brakes the vehicle and holds the height it had at the switch (see
        :meth:`_hold_command`) and SDK commands are ignored."""
        if self.sdk_mode and not sdk_mode:
            self._pilot_hold_z_m = float(self.body.position.y)
            self._pilot_integral_m_s = 0.0
        elif sdk_mode and not self.sdk_mode:
            # Handed back: the autopilot goes on holding (as DJI's does once the onboard
            # computer has control) until the computer sends a command of its own; the last
            # one from before the take-over is stale (it replayed a lean into the wall: found
            # by the fault matrix).
            self._sdk_command = None
        self.sdk_mode = bool(sdk_mode)

    def arm(self) -> None:
        self.armed = True

    def disarm(self) -> None:
        """Motors off: no thrust, no attitude torque (in the air the vehicle falls)."""
        self.armed = False

    def trim_pitch(self, external_torque_n_m: float) -> None:
        """Start the autopilot's disturbance observer at a steady external torque (pymunk's
        sign: counter-clockwise positive), as on a vehicle that was already hovering with it:
        a simulation that starts in the air with its arm's weight to one side does not begin
        with a transient."""
        if self._observer_gain <= 0.0:
            return
        # pymunk's counter-clockwise torque is a negative pitch acceleration.
        d = -_finite("external_torque_n_m", external_torque_n_m) / self.config.moment
        limit = self._disturbance_limit
        self._pitch_disturbance = max(-limit, min(limit, d))

    def set_battery_percent(self, percent: float) -> None:
        """Set the state of charge (a battery-drop fault, or the original's setBatteryPercent,
        aa §9.3)."""
        percent = _finite("percent", percent)
        if not 0.0 <= percent <= 100.0:
            raise ValueError(f"percent must be in [0, 100], got {percent!r}")
        self._charge_fraction = percent / 100.0
        self._voltage_v = self._loaded_voltage_v()

    # ------------------------------------------------------------------ time

    @property
    def step_index(self) -> int:
        """Physics steps taken."""
        return self._step_index

    @property
    def time_s(self) -> float:
        """Simulated time: step index × dt (no accumulated rounding)."""
        return self._step_index * self.dt_s

    def step_to(self, t_s: float) -> int:
        """Advance in whole physics steps to the last step at or before ``t_s``; return the
        number of steps taken. Steps the space itself (see the class docstring)."""
        t_s = _finite("t_s", t_s)
        target = math.floor(t_s / self.dt_s + 1e-9)
        if target < self._step_index:
            raise ValueError(f"cannot step back: t_s {t_s!r} is before the current time "
                             f"{self.time_s!r}")
        steps = target - self._step_index
        step, dt = _ba.space_stepper(self.space), self.dt_s
        for _ in range(steps):
            self.before_physics_step()
            step(dt)
            self.after_physics_step()
        return steps

    def before_physics_step(self) -> None:
        """Autopilot and battery for one step: take the delayed command, apply thrust and the
        attitude torque to the body, advance roll, yaw and the charge."""
        # This runs every physics step (1 kHz), so it works on locals and on the constants of
        # :class:`_StepConstants`; the equations and their order of operations are those of
        # docs/vehicle.md, unchanged (min/max clamps are written as comparisons, which pick
        # the same value).
        k = self._constants
        if k.config is not self.config:  # the config was replaced: take its numbers again
            k = self._constants = _StepConstants.of(self.config)
        dt = self.dt_s
        h = self._handle  # the body's C handle: one Chipmunk call per read (_body_access)
        v = _ba.get_velocity(h)  # (forces do not change it)
        vx, vz = v.x, v.y
        self._velocity_before = (vx, vz)
        external = self.external_force
        incoming = self._sdk_command
        if not self.sdk_mode or incoming is None:
            incoming = self._hold_command()
        if k.delay_steps:
            fifo = self._fifo
            fifo.append(incoming)
            cmd = fifo.popleft()
        else:
            cmd = incoming
        self._applied = cmd
        armed = self.armed
        if armed:
            kp_roll, kp_pitch, kp_yaw, kd_roll, kd_pitch, kd_yaw = k.gains
            tilt = k.tilt_rad
            u = cmd.thrust_normalised
            if u < k.thrust_low:
                u = k.thrust_low
            elif u > k.thrust_high:
                u = k.thrust_high
            ratio = self._voltage_v / k.nominal_voltage_v  # kt now, as thrust_gain_m_s2
            thrust_n = k.mass_kg * (k.kt_nominal_m_s2 * ratio * ratio) * u
            roll_cmd = cmd.roll_rad
            if roll_cmd < -tilt:
                roll_cmd = -tilt
            elif roll_cmd > tilt:
                roll_cmd = tilt
            pitch_cmd = cmd.pitch_rad
            if pitch_cmd < -tilt:
                pitch_cmd = -tilt
            elif pitch_cmd > tilt:
                pitch_cmd = tilt
            pitch = -_ba.get_angle(h)
            pitch_rate = -_ba.get_angular_velocity(h)
            # The autopilot's disturbance observer (VehicleConfig.attitude_observer_time_s):
            # the pitch acceleration of the last step against the one its torque asked for
            # is the disturbance (the arm's weight, a contact), low-passed and cancelled.
            if self._observer_gain > 0.0:
                measured = (pitch_rate - self._pitch_rate_before) * self._inv_dt
                d = self._pitch_disturbance
                d += self._observer_gain * (measured - self._pitch_acc_applied - d)
                limit = self._disturbance_limit
                d = self._pitch_disturbance = limit if d > limit else -limit if d < -limit \
                    else d
            else:
                d = 0.0
            pitch_acc = kp_pitch * (pitch_cmd - pitch) - kd_pitch * pitch_rate - d
            self._pitch_acc_applied = pitch_acc
            self._pitch_rate_before = pitch_rate
            # pymunk's angle is −pitch; the torque uses the vehicle's own moment, so an
            # attached payload (more inertia) slows the response as it would on the real one.
            _ba.set_torque(h, _ba.get_torque(h) - k.moment_kg_m2 * pitch_acc)
            if external is not None:
                # The external force turned into body axes (pymunk's angle -pitch: body x is
                # (cos, sin), body up is (-sin, cos)), plus the thrust along body up, in one
                # force on the body.
                fx, fz = external(self._step_index, vx, vz)
                c, s = math.cos(-pitch), math.sin(-pitch)
                _ba.apply_force_at_local_point(h, (c * fx + s * fz, thrust_n + (c * fz - s * fx)),
                                               (0.0, 0.0))
            elif thrust_n > 0.0:
                _ba.apply_force_at_local_point(h, (0.0, thrust_n), (0.0, 0.0))
            roll_acc = kp_roll * (roll_cmd - self._roll_rad) - kd_roll * self._roll_rate_rad_s
            yaw_rate_cmd = cmd.yaw_rate_rad_s
            yaw_cmd = self._yaw_command_rad = self._yaw_command_rad + yaw_rate_cmd * dt
            yaw_acc = (kp_yaw * (yaw_cmd - self._yaw_rad)
                       + kd_yaw * (yaw_rate_cmd - self._yaw_rate_rad_s))
        else:
            thrust_n = 0.0
            roll_acc = yaw_acc = 0.0
            self._pitch_disturbance = 0.0  # motors off: the observer starts again
            self._pitch_acc_applied = 0.0
            angle = _ba.get_angle(h)
            self._pitch_rate_before = -_ba.get_angular_velocity(h)
            if external is not None:
                fx, fz = external(self._step_index, vx, vz)
                c, s = math.cos(angle), math.sin(angle)
                _ba.apply_force_at_local_point(h, (c * fx + s * fz, c * fz - s * fx), (0.0, 0.0))
        # Semi-implicit Euler, as pymunk integrates the pitch.
        roll_rate = self._roll_rate_rad_s = self._roll_rate_rad_s + roll_acc * dt
        self._roll_rad += roll_rate * dt
        yaw_rate = self._yaw_rate_rad_s = self._yaw_rate_rad_s + yaw_acc * dt
        self._yaw_rad += yaw_rate * dt
        self._thrust_n = thrust_n
        # Battery: the current this step draws, then the voltage kt sees next step (the
        # voltage lags one step so thrust, current and voltage need no simultaneous solve).
        idle_a, a_per_n, amp_seconds, cells, empty_v, span_v, resistance = k.battery
        current = (idle_a + a_per_n * thrust_n) if armed else 0.0
        self._current_a = current
        charge = self._charge_fraction - current * dt / amp_seconds
        charge = self._charge_fraction = charge if charge > 0.0 else 0.0
        # as _loaded_voltage_v(): open-circuit voltage at the charge, less the sag
        self._voltage_v = cells * (empty_v + span_v * charge) - current * resistance

    def after_physics_step(self) -> None:
        """Advance the clock; the step's velocity change (for the IMU) is taken when read."""
        self._velocity_after = None
        self._step_index += 1
        self._imu_cache = None

    @property
    def _accel_world_m_s2(self) -> tuple[float, float]:
        """The world-frame (x, z) acceleration over the last physics step."""
        if self._velocity_after is None:  # the first read since the step: the body's now
            self._velocity_after = self.body.velocity
        vx0, vz0 = self._velocity_before
        vx1, vz1 = self._velocity_after
        inv_dt = self._inv_dt
        return (vx1 - vx0) * inv_dt, (vz1 - vz0) * inv_dt

    # ------------------------------------------------------------------ read-out

    def _hold_command(self) -> _Command:
        """The pilot's stick in manual mode: brake the horizontal motion and hold the height of
        the switch, as a pilot does by eye: slow gains (about a second to stop, a few to win
        back lost height; PILOT_* in docs/vehicle.md), throttle trimmed for what the vehicle
        carries through the integral. No yaw rate; the attitude through the autopilot."""
        v = self.body.velocity
        ez = self._pilot_hold_z_m - float(self.body.position.y)
        self._pilot_integral_m_s += ez * self.dt_s
        ax = -PILOT_BRAKE_PER_S * float(v.x)
        az = (PILOT_KP_Z_PER_S2 * ez - PILOT_KD_Z_PER_S * float(v.y)
              + PILOT_KI_Z_PER_S3 * self._pilot_integral_m_s)
        ax = max(-PILOT_MAX_ACCEL_M_S2, min(PILOT_MAX_ACCEL_M_S2, ax))
        az = max(-PILOT_MAX_ACCEL_M_S2, min(PILOT_MAX_ACCEL_M_S2, az))
        up = GRAVITY_M_S2 + az
        return _Command(0.0, math.atan2(ax, up), 0.0,
                        math.hypot(ax, up) / self.thrust_gain_m_s2)

    def _loaded_voltage_v(self) -> float:
        bat = self.config.battery
        return (bat.open_circuit_voltage_v(self._charge_fraction)
                - self._current_a * bat.internal_resistance_ohm)

    @property
    def thrust_gain_m_s2(self) -> float:
        """The true kt now: kt_nominal (V / V_nominal)² for the vehicle's own mass (a payload
        lowers the effective gain through the physics, not here)."""
        ratio = self._voltage_v / self.config.nominal_voltage_v
        return self.config.kt_nominal_m_s2 * ratio * ratio

    @property
    def thrust_n(self) -> float:
        """The thrust force applied in the last step."""
        return self._thrust_n

    @property
    def applied_command(self) -> tuple[float, float, float, float]:
        """The (roll, pitch, yaw rate, thrust) command the autopilot acted on in the last
        step, after the delay (before the tilt and thrust clamps)."""
        c = self._applied
        return c.roll_rad, c.pitch_rad, c.yaw_rate_rad_s, c.thrust_normalised

    @property
    def battery_percent(self) -> float:
        return 100.0 * self._charge_fraction

    @property
    def battery_voltage_v(self) -> float:
        return self._voltage_v

    @property
    def battery_current_a(self) -> float:
        return self._current_a

    @property
    def position_m(self) -> tuple[float, float, float]:
        """True position (x, y = 0, z)."""
        p = self.body.position
        return p.x, 0.0, p.y

    @property
    def velocity_m_s(self) -> tuple[float, float, float]:
        """True velocity (x, y = 0, z)."""
        v = self.body.velocity
        return v.x, 0.0, v.y

    @property
    def attitude_rad(self) -> tuple[float, float, float]:
        """True (roll, pitch, yaw)."""
        return self._roll_rad, -self.body.angle, self._yaw_rad

    @property
    def attitude_rate_rad_s(self) -> tuple[float, float, float]:
        """True Euler-angle rates (roll, pitch, yaw)."""
        return self._roll_rate_rad_s, -self.body.angular_velocity, self._yaw_rate_rad_s

    @property
    def acceleration_m_s2(self) -> tuple[float, float, float]:
        """True world-frame acceleration over the last physics step (x, y = 0, z)."""
        ax, az = self._accel_world_m_s2
        return ax, 0.0, az

    def imu(self) -> ImuSample:
        """The IMU now. Noise is a function of (seed, step index) alone (see
        :data:`IMU_NOISE_BLOCK_STEPS`), so reading twice in one step gives the same sample and
        the run does not depend on how often it is read."""
        if self._imu_cache is not None:
            return self._imu_cache
        cfg = self.config.imu
        ax, az = self._accel_world_m_s2
        pitch = -self.body.angle
        cp, sp = math.cos(pitch), math.sin(pitch)
        # Body x = (cos θ, −sin θ), body z = (sin θ, cos θ) in world (x, z): R_y(θ)ᵀ.
        fz_world = az + GRAVITY_M_S2
        true_f = (cp * ax - sp * fz_world, 0.0, sp * ax + cp * fz_world)
        # Nine standard normals for this step: row k mod B of the block k // B (as Python
        # floats at once: indexing a numpy array nine times costs more than this).
        block, row = divmod(self._step_index, IMU_NOISE_BLOCK_STEPS)
        if block != self._noise_block:
            self._noise = _stream(self.seed, _IMU_NOISE_WORD, block).standard_normal(
                (IMU_NOISE_BLOCK_STEPS, 9))
            self._noise_block = block
        n0, n1, n2, n3, n4, n5, n6, n7, n8 = self._noise[row].tolist()
        sa, satt, sg = cfg.accel_noise_std_m_s2, cfg.attitude_noise_std_rad, \
            cfg.gyro_noise_std_rad_s
        f = (true_f[0] + sa * n0, true_f[1] + sa * n1, true_f[2] + sa * n2)
        # R^T a = f + R^T g; gravity in body axes is R_y(θ)ᵀ (0, 0, −g) = (g sin θ, 0, −g cos θ).
        body_accel = (f[0] + GRAVITY_M_S2 * sp, f[1], f[2] - GRAVITY_M_S2 * cp)
        pitch_rate = -self.body.angular_velocity
        bias_roll, bias_pitch = self.attitude_bias_rad
        sample = ImuSample(
            t_s=self.time_s,
            specific_force_m_s2=f,
            body_accel_m_s2=body_accel,
            roll_rad=self._roll_rad + bias_roll + satt * n3,
            pitch_rad=pitch + bias_pitch + satt * n4,
            yaw_rad=self._yaw_rad + satt * n5,
            angular_velocity_rad_s=(self._roll_rate_rad_s + sg * n6, pitch_rate + sg * n7,
                                    self._yaw_rate_rad_s + sg * n8),
        )
        self._imu_cache = sample
        return sample

    def signals(self) -> dict[str, float | bool]:
        """The :data:`SIGNAL_NAMES` with their values now: position and velocity true (the
        paper's mocap), roll / pitch / yaw as the autopilot reports them (the IMU's, with the
        bias), battery and switches."""
        x, _, z = self.position_m
        vx, _, vz = self.velocity_m_s
        sample = self.imu()
        return {
            "pose.x": x, "pose.y": 0.0, "pose.z": z,
            "pose.roll": sample.roll_rad, "pose.pitch": sample.pitch_rad,
            "pose.yaw": sample.yaw_rad,
            "velocity.x": vx, "velocity.y": 0.0, "velocity.z": vz,
            "speed": math.hypot(vx, vz),
            "battery.percent": self.battery_percent,
            "battery.voltage": self._voltage_v,
            "autopilot.sdk_mode": self.sdk_mode,
            "autopilot.armed": self.armed,
        }

    def state_snapshot(self) -> tuple[float, ...]:
        """Every number of the simulated state, for bit-identical determinism checks."""
        b = self.body
        return (float(self._step_index), b.position.x, b.position.y, b.angle, b.velocity.x,
                b.velocity.y, b.angular_velocity, self._roll_rad, self._roll_rate_rad_s,
                self._yaw_rad, self._yaw_rate_rad_s, self._yaw_command_rad,
                self._pitch_disturbance, self._pitch_acc_applied, self._pitch_rate_before,
                self._charge_fraction, self._voltage_v, self._current_a, self._thrust_n,
                *self._accel_world_m_s2)
