"""Online system identification (paper section IV): thrust gain (eq. 11-12), roll/pitch bias
(eq. 13-14) and contact force (eq. 15), each against a small numpy simulation of the physics.

The simulated world: z up, g = (0, 0, -9.81) m/s^2, R = Rz Ry Rx; the thrust accelerates the
vehicle along its body z by kt * u, where u is the command sent ``delay`` ticks earlier; the
autopilot reports the fused acceleration without gravity in its body axes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import pytest

from missionlang.estimation.attitude_bias import (
    AttitudeBiasEstimator,
    roll_pitch_of_direction,
    rotation_zyx,
)
from missionlang.estimation.config import (
    GRAVITY_M_S2,
    MATRICE_ATTITUDE_BIAS,
    MATRICE_THRUST_GAIN,
    SENSOR_PLACE_CONTACT_FORCE,
    SIMULATOR_THRUST_GAIN,
    AttitudeBiasConfig,
    ContactForceConfig,
    ThrustGainConfig,
)
from missionlang.estimation.contact_force import ContactForceEstimator
from missionlang.estimation.thrust_gain import ThrustGainEstimator

Vec = npt.NDArray[np.float64]
G = np.array([0.0, 0.0, -GRAVITY_M_S2])
E3 = np.array([0.0, 0.0, 1.0])
DT_S = 0.02  # the original's 20 ms controller tick (aa §6.4)


# ----------------------------------------------------------------------------- thrust gain

@dataclass
class HoverSim:
    """Vertical hover under a PD altitude loop that uses the estimated kt, with a constant tilt
    and a thrust that acts ``delay`` ticks after it is commanded."""

    kt_true: Callable[[float], float]
    delay: int
    roll_rad: float = 0.05
    pitch_rad: float = -0.03
    noise_m_s2: float = 0.0
    excitation: float = 0.0  # amplitude of a sine added to the command (units of command)
    seed: int = 0
    z_m: float = 0.0
    vz_m_s: float = 0.0
    commands: list[float] = field(default_factory=list)

    def run(self, est: ThrustGainEstimator, t0_s: float, t1_s: float,
            on_tick: Callable[[float], None] | None = None) -> list[tuple[float, float]]:
        rng = np.random.default_rng(self.seed + int(t0_s * 1000))
        rotation = rotation_zyx(self.roll_rad, self.pitch_rad, 0.3)
        tilt = math.cos(self.roll_rad) * math.cos(self.pitch_rad)
        history: list[tuple[float, float]] = []
        k0 = round(t0_s / DT_S)
        for k in range(k0, round(t1_s / DT_S)):
            t = k * DT_S
            if on_tick is not None:
                on_tick(t)
            # the command acting now was sent `delay` ticks ago (hover guess before the start)
            u_acting = (self.commands[-self.delay] if len(self.commands) >= self.delay
                        else GRAVITY_M_S2 / (0.16 * tilt))
            a_world = self.kt_true(t) * u_acting * (rotation @ E3) + G
            a_body = rotation.T @ a_world + rng.normal(0.0, self.noise_m_s2, 3)
            kt_hat = est.update(t, self.roll_rad, self.pitch_rad, a_body)
            a_z_cmd = -4.0 * self.z_m - 3.0 * self.vz_m_s
            u = (a_z_cmd + GRAVITY_M_S2) / (kt_hat * tilt)
            u += self.excitation * math.sin(2.0 * math.pi * 0.7 * t)
            est.record_command(t, u)
            self.commands.append(u)
            self.vz_m_s += a_world[2] * DT_S
            self.z_m += self.vz_m_s * DT_S
            history.append((t, kt_hat))
        return history


def test_kt_converges_from_016_to_true_01() -> None:
    est = ThrustGainEstimator()  # kt 0.16 (aa §6.7), true 0.1 at the lower clamp
    assert est.kt == 0.16
    HoverSim(kt_true=lambda t: 0.1, delay=1).run(est, 0.0, 10.0)
    assert abs(est.kt - 0.1) < 1e-5


@pytest.mark.parametrize("delay", [1, 5, 10])
def test_kt_converges_inside_the_range_with_the_right_delay(delay: int) -> None:
    config = ThrustGainConfig(kt_min=0.05, delay_ticks=delay)
    est = ThrustGainEstimator(config)
    sim = HoverSim(kt_true=lambda t: 0.1, delay=delay, excitation=5.0)
    sim.run(est, 0.0, 20.0)
    assert abs(est.kt - 0.1) < 1e-5
    # the delay matters: pairing the samples with the wrong commands leaves an error
    wrong = ThrustGainEstimator(ThrustGainConfig(kt_min=0.05, delay_ticks=delay + 3))
    HoverSim(kt_true=lambda t: 0.1, delay=delay, excitation=5.0).run(wrong, 0.0, 20.0)
    assert abs(wrong.kt - 0.1) > 1e-4


def test_kt_converges_with_imu_noise() -> None:
    est = ThrustGainEstimator(ThrustGainConfig(kt_min=0.05, delay_ticks=10))
    history = HoverSim(kt_true=lambda t: 0.1, delay=10, noise_m_s2=0.05, seed=3).run(
        est, 0.0, 30.0)
    late = np.array([kt for t, kt in history if t > 10.0])
    assert abs(late.mean() - 0.1) < 2e-4
    assert late.std() < 1e-3


def test_kt_is_clamped_to_its_range() -> None:
    est = ThrustGainEstimator()
    HoverSim(kt_true=lambda t: 0.05, delay=1).run(est, 0.0, 5.0)
    assert est.kt == 0.1  # kt_min
    est = ThrustGainEstimator()
    HoverSim(kt_true=lambda t: 0.4, delay=1).run(est, 0.0, 5.0)
    assert est.kt == 0.25  # kt_max


def test_payload_pick_up_drops_kt_and_drop_off_raises_it() -> None:
    """Fig. 3: kt = thrust constant / mass falls at a pick-up, rises at a drop-off, and trends
    down as the battery sags."""
    mass_kg, payload_kg = 2.0, 0.15  # payloads of 120-170 g (paper section VI-A)
    pick_s, drop_s = 20.0, 40.0

    def kt_true(t: float) -> float:
        thrust_per_kg = 0.34 * (1.0 - 0.001 * t)  # battery sag: mine, about 6 % per minute
        carried = payload_kg if pick_s <= t < drop_s else 0.0
        return thrust_per_kg / (mass_kg + carried)

    est = ThrustGainEstimator(MATRICE_THRUST_GAIN)

    def mission(t: float) -> None:  # what the pick-place mission does (aa §4.4, §5.2)
        if abs(t - pick_s) < DT_S / 2:
            est.use_pickup_mixing_gain()
        if abs(t - (pick_s + 2.0)) < DT_S / 2:
            est.reset_mixing_gain()

    history = HoverSim(kt_true=kt_true, delay=10, noise_m_s2=0.05, seed=1).run(
        est, 0.0, 60.0, on_tick=mission)

    def mean_kt(t0: float, t1: float) -> float:
        return float(np.mean([kt for t, kt in history if t0 <= t < t1]))

    before, carrying, after = mean_kt(15, 20), mean_kt(30, 40), mean_kt(50, 60)
    assert carrying < before and after > carrying
    # the drop is the mass ratio (corrected for the battery sag between the windows)
    sag = (1.0 - 0.001 * 35.0) / (1.0 - 0.001 * 17.5)
    assert carrying / before == pytest.approx(sag * mass_kg / (mass_kg + payload_kg), rel=3e-3)
    assert mean_kt(55, 60) < mean_kt(5, 10)  # the downward battery trend of Fig. 3


def test_pickup_mixing_gain_adapts_faster_and_freeze_holds() -> None:
    def settle_time(boost: bool) -> float:
        est = ThrustGainEstimator(ThrustGainConfig(kt_initial=0.16, mixing_gain=0.05,
                                                   pickup_mixing_gain=0.4))
        sim = HoverSim(kt_true=lambda t: 0.16, delay=1)
        sim.run(est, 0.0, 2.0)
        if boost:
            est.use_pickup_mixing_gain()
        assert est.mixing_gain == (0.4 if boost else 0.05)
        sim.kt_true = lambda t: 0.15
        history = sim.run(est, 2.0, 10.0)
        return next(t for t, kt in history if abs(kt - 0.15) < 1e-4) - 2.0

    assert settle_time(boost=True) < 0.3 * settle_time(boost=False)

    est = ThrustGainEstimator()
    sim = HoverSim(kt_true=lambda t: 0.16, delay=1)
    sim.run(est, 0.0, 1.0)
    est.freeze()
    assert est.mixing_gain == 0.0
    sim.kt_true = lambda t: 0.12  # a contact force looks like a kt change: kt must hold
    sim.run(est, 1.0, 3.0)
    assert est.kt == pytest.approx(0.16, abs=1e-12)
    est.reset_mixing_gain()
    assert est.mixing_gain == 0.1


def test_thrust_gain_buffer_reset_and_low_command() -> None:
    est = ThrustGainEstimator(ThrustGainConfig(delay_ticks=3))
    accel = np.zeros(3)
    for k in range(3):  # buffer not yet full: no change
        assert est.update(k * DT_S, 0.0, 0.0, accel + 1.0) == 0.16
        est.record_command(k * DT_S, 50.0)
    assert est.update(3 * DT_S, 0.0, 0.0, accel) != 0.16  # full: (0 + 9.81) / 50 = 0.196 pulls
    est.clear_buffer()
    assert est.update(4 * DT_S, 0.0, 0.0, accel + 5.0) == est.kt  # empty again
    kt = est.kt
    for k in range(5, 8):
        est.record_command(k * DT_S, 0.0)  # motors idle: samples say nothing
    assert est.update(8 * DT_S, 0.0, 0.0, accel) == kt
    est.reset()
    assert (est.kt, est.mixing_gain, est.last_update_s) == (0.16, 0.1, None)
    est.reset(kt=0.2)
    assert est.kt == 0.2
    assert est.thrust_command_for(GRAVITY_M_S2) == pytest.approx(GRAVITY_M_S2 / 0.2)


# ----------------------------------------------------------------------------- attitude bias

@pytest.mark.parametrize("bias_deg", [(0.5, -0.5), (0.5, 0.3), (-1.0, 2.0)])
def test_roll_pitch_bias_is_recovered_in_manoeuvring_flight(
        bias_deg: tuple[float, float]) -> None:
    """The IMU reports true attitude + bias; the fused acceleration is right in world axes,
    expressed in the (biased) IMU axes. Eq. 13-14 recover the bias while the vehicle flies."""
    bias = np.radians(bias_deg)
    rng = np.random.default_rng(7)
    est = AttitudeBiasEstimator()
    for k in range(3000):
        t = k * DT_S
        roll_true = 0.15 * math.sin(0.9 * t)
        pitch_true = 0.1 * math.cos(0.4 * t)
        yaw = 0.5 * t
        thrust = GRAVITY_M_S2 * (1.0 + 0.2 * math.sin(1.3 * t))
        a_world = thrust * (rotation_zyx(roll_true, pitch_true, yaw) @ E3) + G
        roll_meas, pitch_meas = roll_true + bias[0], pitch_true + bias[1]
        a_body = rotation_zyx(roll_meas, pitch_meas, yaw).T @ a_world
        est.update(t, roll_meas, pitch_meas, a_body + rng.normal(0.0, 0.02, 3))
    assert est.roll_bias_rad == pytest.approx(bias[0], abs=math.radians(0.02))
    assert est.pitch_bias_rad == pytest.approx(bias[1], abs=math.radians(0.02))


def test_roll_pitch_bias_from_a_body_fixed_accelerometer_in_hover() -> None:
    """The other reading of "body acceleration" (a strapdown sensor in the true body axes):
    in hover it is zero, so the bias is recovered the same way."""
    bias = np.radians([0.5, -0.5])
    est = AttitudeBiasEstimator()
    for k in range(500):
        est.update(k * DT_S, bias[0], bias[1], np.zeros(3))  # level truth, biased report
    assert (est.roll_bias_rad, est.pitch_bias_rad) == pytest.approx(tuple(bias), abs=1e-9)


def test_bias_correction_gives_the_desired_true_attitude_and_is_clamped() -> None:
    bias = (0.01, -0.02)
    est = AttitudeBiasEstimator(AttitudeBiasConfig(mixing_gain=1.0))
    est.update(0.0, bias[0], bias[1], np.zeros(3))
    roll_cmd, pitch_cmd = est.correct(0.1, -0.05)
    # the autopilot drives its *measured* attitude (true + bias) to the command
    assert (roll_cmd - bias[0], pitch_cmd - bias[1]) == pytest.approx((0.1, -0.05))
    big = AttitudeBiasEstimator()
    for k in range(200):
        big.update(k * DT_S, 0.2, -0.2, np.zeros(3))
    assert (big.roll_bias_rad, big.pitch_bias_rad) == (0.05, -0.05)  # max_rp_bias, aa §6.7
    big.freeze()
    big.update(5.0, 0.0, 0.0, np.zeros(3))
    assert big.roll_bias_rad == 0.05
    big.reset()
    assert (big.roll_bias_rad, big.pitch_bias_rad, big.mixing_gain) == (0.0, 0.0, 0.1)
    matrice = AttitudeBiasEstimator(MATRICE_ATTITUDE_BIAS)
    assert (matrice.roll_bias_rad, matrice.pitch_bias_rad) == (0.005, -0.015)


def test_free_fall_samples_are_skipped() -> None:
    est = AttitudeBiasEstimator(AttitudeBiasConfig(mixing_gain=1.0))
    assert est.update(0.0, 0.01, 0.0, np.array([0.0, 0.0, -GRAVITY_M_S2])) == (0.0, 0.0)


def test_roll_pitch_of_direction_inverts_the_zyx_rotation() -> None:
    rng = np.random.default_rng(11)
    for roll, pitch in rng.uniform(-1.2, 1.2, size=(50, 2)):
        direction = rotation_zyx(roll, pitch, 0.0) @ E3 * 7.0
        assert roll_pitch_of_direction(direction) == pytest.approx((roll, pitch), abs=1e-12)


# ----------------------------------------------------------------------------- contact force

@dataclass
class WallSim:
    """The vehicle faces a wall at heading ``yaw`` and moves along that heading only; the wall
    is a stiff, damped spring; ``stuck`` makes it hold both ways (an adhered payload). The
    autopilot tilts the thrust by ``pitch`` (forward positive) and holds altitude exactly."""

    yaw_rad: float = 0.6
    mass_kg: float = 2.2
    kt: float = 0.17
    delay: int = 10
    noise_m_s2: float = 0.03
    wall_m: float = 0.3
    stiffness_n_per_m: float = 2000.0
    damping_n_s_per_m: float = 60.0
    x_m: float = 0.0
    v_m_s: float = 0.0
    commands: list[float] = field(default_factory=list)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(5))

    def wall_force_n(self, stuck: bool) -> float:
        penetration = self.x_m - self.wall_m
        if penetration <= 0.0 and not stuck:
            return 0.0
        force = -self.stiffness_n_per_m * penetration - self.damping_n_s_per_m * self.v_m_s
        return force if stuck else min(force, 0.0)

    def run(self, est: ContactForceEstimator, t0_s: float, t1_s: float, pitch_rad: float,
            stuck: bool = False, forward_accel: Callable[[float], float] | None = None
            ) -> list[float]:
        heading = np.array([math.cos(self.yaw_rad), math.sin(self.yaw_rad), 0.0])
        normals = []
        for k in range(round(t0_s / DT_S), round(t1_s / DT_S)):
            t = k * DT_S
            pitch = pitch_rad if forward_accel is None else math.atan(
                forward_accel(t) / GRAVITY_M_S2)
            u = GRAVITY_M_S2 / (self.kt * math.cos(pitch))  # level altitude
            rotation = rotation_zyx(0.0, pitch, self.yaw_rad)
            acting = self.commands[-self.delay] if len(self.commands) >= self.delay else u
            thrust_world = self.kt * acting * (rotation @ E3) + G
            # one tick of physics along the heading, in fine steps for the stiff wall
            forward = float(thrust_world @ heading)
            a_along = 0.0
            for _ in range(20):
                a_along = forward + self.wall_force_n(stuck) / self.mass_kg
                self.v_m_s += a_along * DT_S / 20
                self.x_m += self.v_m_s * DT_S / 20
            a_world = a_along * heading + np.array([0.0, 0.0, thrust_world[2]])
            a_body = rotation.T @ a_world + self.rng.normal(0.0, self.noise_m_s2, 3)
            est.update(t, 0.0, pitch, self.yaw_rad, a_body)
            est.record_command(t, self.kt * u)
            self.commands.append(u)
            normals.append(est.normal_m_s2())
        return normals


@pytest.mark.parametrize("config", [ContactForceConfig(delay_ticks=10),
                                    SENSOR_PLACE_CONTACT_FORCE], ids=["default", "deployed"])
def test_push_is_negative_and_pull_is_positive(config: ContactForceConfig) -> None:
    """Fig. 4 / aa §4.5: pressing against the wall gives a negative normal estimate that
    crosses the placing threshold; pulling on the stuck payload gives a positive one."""
    placing, checking = -0.3, 0.15  # deployed thresholds, aa §7.2
    sim = WallSim()
    est = ContactForceEstimator(config)
    free = sim.run(est, 0.0, 3.0, pitch_rad=0.0)
    assert max(abs(n) for n in free[-50:]) < 0.05
    sim.run(est, 3.0, 6.0, pitch_rad=0.05)  # fly forward into the wall
    pushing = sim.run(est, 6.0, 16.0, pitch_rad=0.05)
    assert sim.x_m > sim.wall_m  # in contact
    assert pushing[-1] == pytest.approx(-GRAVITY_M_S2 * math.tan(0.05), abs=0.05)
    assert min(pushing) < placing
    est.reset()
    pulling = sim.run(est, 16.0, 26.0, pitch_rad=-0.03, stuck=True)
    assert pulling[-1] == pytest.approx(GRAVITY_M_S2 * math.tan(0.03), abs=0.05)
    assert max(pulling) > checking
    # the same numbers in world axes: along the heading, and as heading-frame x
    heading = [math.cos(sim.yaw_rad), math.sin(sim.yaw_rad), 0.0]
    assert est.along(heading) == pytest.approx(pulling[-1], abs=1e-12)
    assert est.in_heading_frame(sim.yaw_rad)[0] == pytest.approx(pulling[-1], abs=1e-12)


def test_free_acceleration_is_not_mistaken_for_a_contact_force() -> None:
    sim = WallSim(wall_m=100.0)
    est = ContactForceEstimator(ContactForceConfig(delay_ticks=10))
    normals = sim.run(est, 0.0, 10.0, pitch_rad=0.0,
                      forward_accel=lambda t: 0.8 * math.sin(1.5 * t))
    assert max(abs(n) for n in normals[100:]) < 0.05
    assert np.all(np.abs(est.estimate_world_m_s2) < 0.05)


def test_contact_force_reset_and_clamp() -> None:
    est = ContactForceEstimator(ContactForceConfig(mixing_gain=1.0, max_bias_m_s2=0.5))
    est.record_command(0.0, GRAVITY_M_S2)
    out = est.update(0.02, 0.0, 0.0, 0.0, [-2.0, 0.1, 0.0])  # a hard shove backwards
    assert out == pytest.approx([-0.5, 0.1, 0.0])  # each component clamped to +/-max_bias
    assert est.normal_m_s2(0.0) == pytest.approx(-0.5)
    est.reset()
    assert np.all(est.estimate_world_m_s2 == 0.0)
    assert est.last_update_s is None
    # the buffer is empty after a reset: the next sample changes nothing
    assert np.all(est.update(0.04, 0.0, 0.0, 0.0, [-2.0, 0.0, 0.0]) == 0.0)
    with pytest.raises(ValueError, match="pass yaw_rad"):
        ContactForceEstimator().normal_m_s2()


# ----------------------------------------------------------------------------- invalid settings

@pytest.mark.parametrize("kwargs, message", [
    ({"mixing_gain": 1.5}, "mixing_gain should be between 0 and 1"),
    ({"mixing_gain": -0.1}, "mixing_gain should be between 0 and 1"),
    ({"pickup_mixing_gain": 2.0}, "pickup_mixing_gain should be between 0 and 1"),
    ({"delay_ticks": 0}, "at least 1 tick"),
    ({"delay_ticks": 2.5}, "must be an int"),
    ({"kt_initial": 0.3}, "less than or equal to maximum: 0.25"),
    ({"kt_initial": 0.05}, "greater than or equal to minimum: 0.1"),
    ({"kt_min": 0.3, "kt_max": 0.2, "kt_initial": 0.25}, "kt_min <= kt_max"),
    ({"kt_initial": float("nan")}, "kt_initial must be finite"),
    ({"mixing_gain": float("inf")}, "mixing_gain must be finite"),
    ({"min_thrust_cmd": 0.0}, "min_thrust_cmd must be > 0"),
])
def test_invalid_thrust_gain_settings_raise(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ThrustGainConfig(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("make, message", [
    (lambda: AttitudeBiasConfig(mixing_gain=1.01), "mixing_gain should be between 0 and 1"),
    (lambda: AttitudeBiasConfig(max_bias_rad=-1.0), "max_bias_rad must be >= 0"),
    (lambda: AttitudeBiasConfig(initial_roll_bias_rad=0.1), "outside \\+/-max_bias_rad"),
    (lambda: ContactForceConfig(mixing_gain=-0.5), "mixing_gain should be between 0 and 1"),
    (lambda: ContactForceConfig(delay_ticks=0), "at least 1 tick"),
    (lambda: ContactForceConfig(max_bias_m_s2=0.0), "max_bias_m_s2 must be > 0"),
    (lambda: ContactForceConfig(max_bias_m_s2=float("nan")), "must be finite"),
])
def test_invalid_other_settings_raise(make: Callable[[], object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()


def test_invalid_runtime_inputs_raise() -> None:
    kt = ThrustGainEstimator()
    with pytest.raises(ValueError, match="body_accel_m_s2 must be finite"):
        kt.update(0.0, 0.0, 0.0, [0.0, float("nan"), 0.0])
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        kt.update(0.0, 0.0, 0.0, [0.0, 0.0])
    with pytest.raises(ValueError, match="roll_rad must be finite"):
        kt.update(0.0, float("inf"), 0.0, np.zeros(3))
    with pytest.raises(ValueError, match="thrust_cmd must be finite"):
        kt.record_command(0.0, float("nan"))
    with pytest.raises(ValueError, match="mixing gain should be between 0 and 1"):
        kt.set_mixing_gain(1.2)
    with pytest.raises(ValueError, match="outside its range"):
        kt.reset(kt=0.5)
    kt.update(1.0, 0.0, 0.0, np.zeros(3))
    with pytest.raises(ValueError, match="time went backwards"):
        kt.record_command(0.5, 60.0)
    bias = AttitudeBiasEstimator()
    with pytest.raises(ValueError, match="pitch_rad must be finite"):
        bias.update(0.0, 0.0, float("nan"), np.zeros(3))
    with pytest.raises(ValueError, match="mixing gain should be between 0 and 1"):
        bias.set_mixing_gain(-0.1)
    force = ContactForceEstimator()
    with pytest.raises(ValueError, match="yaw_rad must be finite"):
        force.update(0.0, 0.0, 0.0, float("nan"), np.zeros(3))
    with pytest.raises(ValueError, match="t_s must be finite"):
        force.record_command(float("nan"), 9.81)
    with pytest.raises(ValueError, match="direction must not be the zero vector"):
        force.along([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="bool"):
        force.record_command(0.0, True)


def test_presets_cite_the_deployed_values() -> None:
    assert (MATRICE_THRUST_GAIN.kt_initial, MATRICE_THRUST_GAIN.delay_ticks,
            MATRICE_THRUST_GAIN.mixing_gain) == (0.18, 10, 0.2)
    assert SIMULATOR_THRUST_GAIN.delay_ticks == 10
    assert (SENSOR_PLACE_CONTACT_FORCE.mixing_gain, SENSOR_PLACE_CONTACT_FORCE.max_bias_m_s2,
            SENSOR_PLACE_CONTACT_FORCE.delay_ticks) == (0.01, 3.0, 10)
