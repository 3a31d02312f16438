"""The simulated vehicle (src/missionlang/sim/vehicle.py) against analytic values: free fall,
hover, the second-order attitude step, the command delay, the battery and kt, the IMU (hover,
push, contact, payload), seeded bias and noise, the manual switch, determinism."""

from __future__ import annotations

import math
from dataclasses import replace

import pymunk
import pytest

from missionlang.control.acceleration import RPYTCommand
from missionlang.control.mpc_model import QuadModelParams
from missionlang.signals import STANDARD_SIGNALS, SignalType
from missionlang.sim.vehicle import (
    GRAVITY_M_S2,
    SIGNAL_NAMES,
    BatteryConfig,
    ImuConfig,
    Vehicle,
    VehicleConfig,
)

pytestmark = pytest.mark.sim

G = GRAVITY_M_S2
QUIET_IMU = ImuConfig(accel_noise_std_m_s2=0.0, attitude_noise_std_rad=0.0,
                      gyro_noise_std_rad_s=0.0, attitude_bias_rad=(0.0, 0.0))
# No sag and a practically endless charge: kt stays at its nominal value.
STIFF_BATTERY = BatteryConfig(capacity_ah=1e9, internal_resistance_ohm=0.0)


def cmd(thrust: float, pitch: float = 0.0, roll: float = 0.0,
        yaw_rate: float = 0.0) -> RPYTCommand:
    return RPYTCommand(roll_rad=roll, pitch_rad=pitch, yaw_rate_rad_s=yaw_rate,
                       thrust_normalised=thrust, thrust_m_s2=0.0)


def quiet(**changes: object) -> VehicleConfig:
    base = VehicleConfig(imu=QUIET_IMU, battery=STIFF_BATTERY)
    return replace(base, **changes)  # type: ignore[arg-type]


def hover_u(vehicle: Vehicle) -> float:
    return G / vehicle.thrust_gain_m_s2


def step_response(zeta: float, wn: float, t: float) -> float:
    """Unit step response of y'' + 2 ζ ω y' + ω² y = ω² from rest."""
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        return 1.0 - math.exp(-zeta * wn * t) * (
            math.cos(wd * t) + zeta / math.sqrt(1.0 - zeta * zeta) * math.sin(wd * t))
    root = wn * math.sqrt(zeta * zeta - 1.0)
    s1, s2 = -zeta * wn + root, -zeta * wn - root
    return 1.0 + (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s1 - s2)


def settling_time(values: list[float], dt: float, band: float = 0.02) -> float:
    outside = [i for i, y in enumerate(values) if abs(y - 1.0) > band]
    return (outside[-1] + 1) * dt if outside else 0.0


# ---------------------------------------------------------------------------- free fall, hover

@pytest.mark.parametrize("rate_hz", [1000.0, 10000.0])
def test_free_fall_matches_analytic(rate_hz: float) -> None:
    v = Vehicle(quiet(command_delay_steps=0, physics_rate_hz=rate_hz,
                      start_position_m=(0.0, 50.0)))
    v.command(cmd(0.0))
    v.step_to(1.0)
    dt, n, t = v.dt_s, v.step_index, v.time_s
    assert n == round(rate_hz)
    x, y, z = v.position_m
    # pymunk's step moves the position with the velocity before it integrates the forces,
    # so exactly z_n = z0 - g dt² n (n - 1) / 2 and v_n = -g n dt.
    assert z == pytest.approx(50.0 - G * dt * dt * n * (n - 1) / 2, abs=1e-9)
    assert v.velocity_m_s[2] == pytest.approx(-G * t, abs=1e-9)
    # The analytic z0 - g t²/2 to within the integrator's first-order term g dt t / 2.
    assert abs(z - (50.0 - G * t * t / 2)) <= G * dt * t / 2 + 1e-9
    assert x == 0.0 and y == 0.0
    assert v.imu().specific_force_m_s2 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_disarmed_vehicle_falls() -> None:
    v = Vehicle(quiet(armed_at_start=False, start_position_m=(0.0, 10.0)))
    assert not v.signals()["autopilot.armed"]
    v.step_to(0.5)
    assert v.thrust_n == 0.0
    assert v.velocity_m_s[2] == pytest.approx(-G * 0.5, abs=1e-9)
    assert v.battery_current_a == 0.0


def test_hover_holds_altitude() -> None:
    v = Vehicle(quiet())
    z0 = v.position_m[2]
    v.command(cmd(hover_u(v)))
    for k in range(1, 51):
        v.step_to(k * 0.1)
        assert abs(v.position_m[2] - z0) < 1e-3
    assert v.time_s == pytest.approx(5.0)
    assert abs(v.position_m[0]) < 1e-9 and abs(v.attitude_rad[1]) < 1e-12


def test_vehicle_starts_in_hold_and_uses_nominal_kt() -> None:
    v = Vehicle(quiet())
    assert v.thrust_gain_m_s2 == pytest.approx(0.18)  # aa §7.2 Matrice kt at full charge
    z0 = v.position_m[2]
    v.step_to(2.0)  # nothing commanded: the autopilot holds
    assert abs(v.position_m[2] - z0) < 1e-6


# ---------------------------------------------------------------------------- attitude, delay

@pytest.mark.parametrize("kd_pitch", [7.0, 2.4], ids=["original-zeta-0.875", "zeta-0.3"])
def test_pitch_step_is_second_order(kd_pitch: float) -> None:
    params = QuadModelParams(kd_rpy_per_s=(8.17, kd_pitch, 3.33))
    v = Vehicle(quiet(command_delay_steps=0, attitude=params))
    step_rad = 0.1
    v.command(cmd(hover_u(v), pitch=step_rad, roll=step_rad))
    pitch, roll = [], []
    for k in range(1, 3001):
        v.step_to(k * v.dt_s)
        _, p, _ = v.attitude_rad
        pitch.append(p / step_rad)
        roll.append(v.attitude_rad[0] / step_rad)
    wn = params.natural_frequency_rad_s[1]
    zeta = params.damping_ratio[1]
    dt = v.dt_s
    analytic = [step_response(zeta, wn, (k + 1) * dt) for k in range(len(pitch))]
    assert max(abs(a - b) for a, b in zip(pitch, analytic, strict=True)) < 5e-3
    overshoot = max(pitch) - 1.0
    expected_overshoot = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    # The 1 kHz integration is slightly less damped than the continuous model: 0.25 % of the
    # step more overshoot at ζ = 0.3.
    assert overshoot == pytest.approx(expected_overshoot, abs=4e-3)
    fine = [step_response(zeta, wn, k * 1e-4) for k in range(1, 30001)]
    assert settling_time(pitch, dt) == pytest.approx(settling_time(fine, 1e-4), abs=0.01)
    # Roll: the same model with its own (overdamped, ζ = 1.02) gains; no overshoot.
    zeta_r, wn_r = params.damping_ratio[0], params.natural_frequency_rad_s[0]
    roll_analytic = [step_response(zeta_r, wn_r, (k + 1) * dt) for k in range(len(roll))]
    assert max(abs(a - b) for a, b in zip(roll, roll_analytic, strict=True)) < 5e-3
    assert max(roll) <= 1.0 + 1e-6
    # Pitch tilts the thrust: the vehicle accelerates towards +x; roll moves nothing planar.
    assert v.velocity_m_s[0] > 0.0 and v.position_m[1] == 0.0


def test_yaw_integrates_the_yaw_rate_command() -> None:
    v = Vehicle(quiet(command_delay_steps=0))
    v.command(cmd(hover_u(v), yaw_rate=0.5))
    v.step_to(5.0)
    # First-order rate response, time constant 1 / kd_yaw = 0.3 s (aa §6.9): after 5 s the
    # rate has converged and yaw lags the integrated command by about rate × 0.3 s.
    assert v.attitude_rate_rad_s[2] == pytest.approx(0.5, abs=1e-3)
    assert v.attitude_rad[2] == pytest.approx(0.5 * 5.0 - 0.5 / 3.33, abs=0.02)


def test_command_delay_shifts_the_response() -> None:
    def run(delay: int) -> list[float]:
        v = Vehicle(quiet(command_delay_steps=delay))
        v.command(cmd(hover_u(v)))
        v.step_to(0.2)
        v.command(cmd(hover_u(v), pitch=0.1))
        out = []
        for k in range(1, 601):
            v.step_to(0.2 + k * v.dt_s)
            out.append(v.attitude_rad[1])
        return out

    prompt, delayed = run(0), run(50)
    # pymunk moves the angle with the rate from before the step, so the response shows from
    # the second step after the command reaches the autopilot.
    assert all(p == 0.0 for p in delayed[:51]) and prompt[1] > 0.0 and delayed[51] > 0.0
    assert delayed[50:] == prompt[:-50]


def test_tilt_and_thrust_commands_are_clamped() -> None:
    v = Vehicle(quiet(command_delay_steps=0))
    v.command(cmd(500.0, pitch=1.4))
    v.step_to(3.0)
    assert v.attitude_rad[1] == pytest.approx(v.config.max_tilt_command_rad, abs=1e-3)
    assert v.thrust_n == pytest.approx(v.config.mass_kg * v.thrust_gain_m_s2 * 100.0)
    with pytest.raises(ValueError, match="thrust_normalised"):
        v.command(cmd(math.nan))


# ---------------------------------------------------------------------------- battery, kt

def test_battery_drains_and_kt_follows_voltage() -> None:
    battery = BatteryConfig(capacity_ah=0.05)
    v = Vehicle(replace(VehicleConfig(), battery=battery, command_delay_steps=0))
    kt0, volts0, pct0 = v.thrust_gain_m_s2, v.battery_voltage_v, v.battery_percent
    assert (kt0, pct0) == (pytest.approx(0.18), 100.0)
    v.command(cmd(hover_u(v)))
    charge_as = 0.0
    for k in range(1, 1001):
        v.step_to(k * v.dt_s)
        assert v.battery_current_a == pytest.approx(
            battery.idle_current_a + battery.current_per_thrust_a_n * v.thrust_n)
        charge_as += v.battery_current_a * v.dt_s
    # Coulomb counting: the charge drawn is the integrated current.
    drawn = 100.0 * charge_as / (3600.0 * battery.capacity_ah)
    assert pct0 - v.battery_percent == pytest.approx(drawn, rel=1e-9)
    for t in (10.0, 20.0):
        v.command(cmd(hover_u(v)))
        v.step_to(t)
    volts, pct = v.battery_voltage_v, v.battery_percent
    assert pct < pct0 - 50.0 and volts < volts0
    expected_v = (battery.open_circuit_voltage_v(pct / 100.0)
                  - v.battery_current_a * battery.internal_resistance_ohm)
    assert volts == pytest.approx(expected_v)
    assert v.thrust_gain_m_s2 == pytest.approx(0.18 * (volts / battery.full_voltage_v) ** 2)
    assert v.thrust_gain_m_s2 < kt0
    sig = v.signals()
    assert sig["battery.percent"] == pct and sig["battery.voltage"] == volts


def test_current_scales_with_thrust_and_battery_can_be_set() -> None:
    v = Vehicle(quiet(command_delay_steps=0))
    v.command(cmd(40.0))
    v.step_to(0.01)
    low = v.battery_current_a
    v.command(cmd(80.0))
    v.step_to(0.02)
    high = v.battery_current_a
    idle = v.config.battery.idle_current_a
    assert high - idle == pytest.approx(2.0 * (low - idle))
    v.set_battery_percent(30.0)
    assert v.battery_percent == 30.0
    with pytest.raises(ValueError):
        v.set_battery_percent(120.0)


def test_attached_payload_lowers_the_effective_thrust_gain() -> None:
    """A package jointed to the body: the thrust is unchanged, the mass the physics moves
    grows, so the gain the IMU sees (aa §6.7's eq. 11) drops by m / (m + m_payload)."""
    v = Vehicle(quiet(command_delay_steps=0))
    payload = pymunk.Body(0.15, 1e-4)
    payload.position = v.body.position + (0.0, -0.3)
    joint = pymunk.PivotJoint(v.body, payload, v.body.position + (0.0, -0.3))
    v.space.add(payload, pymunk.Circle(payload, 0.02), joint)
    u = hover_u(v)
    v.command(cmd(u))
    v.step_to(0.5)
    imu = v.imu()
    kt_seen = (imu.body_accel_m_s2[2] + G * math.cos(imu.roll_rad) * math.cos(imu.pitch_rad)) / u
    m = v.config.mass_kg
    assert kt_seen == pytest.approx(v.thrust_gain_m_s2 * m / (m + 0.15), rel=1e-3)
    assert v.velocity_m_s[2] < 0.0  # hover thrust for the bare vehicle: it sinks


# ---------------------------------------------------------------------------- IMU

def test_imu_reads_plus_g_in_hover_and_feels_a_push() -> None:
    v = Vehicle(quiet())
    v.command(cmd(hover_u(v)))
    v.step_to(1.0)
    sample = v.imu()
    assert sample.specific_force_m_s2 == pytest.approx((0.0, 0.0, G), abs=1e-6)
    assert sample.body_accel_m_s2 == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
    push_n = (6.0, 3.0)
    v.body.apply_force_at_world_point(push_n, v.body.position)
    v.step_to(1.001)
    m = v.config.mass_kg
    f = v.imu().specific_force_m_s2
    assert f[0] == pytest.approx(push_n[0] / m, abs=1e-6)
    assert f[2] == pytest.approx(G + push_n[1] / m, abs=1e-6)
    v.step_to(1.002)  # the push lasted one step
    assert v.imu().specific_force_m_s2[0] == pytest.approx(0.0, abs=1e-6)


def test_imu_body_frame_when_pitched() -> None:
    v = Vehicle(quiet(command_delay_steps=0, start_position_m=(0.0, 5.0)))
    v.command(cmd(hover_u(v), pitch=0.2))
    v.step_to(3.0)  # settled: the only specific force is thrust along body z
    _, pitch, _ = v.attitude_rad
    f = v.imu().specific_force_m_s2
    assert pitch == pytest.approx(0.2, abs=1e-4)
    assert f == pytest.approx((0.0, 0.0, v.thrust_n / v.config.mass_kg), abs=1e-6)
    ax, _, az = v.acceleration_m_s2
    assert ax == pytest.approx(v.thrust_n / v.config.mass_kg * math.sin(pitch), abs=1e-6)
    assert az == pytest.approx(v.thrust_n / v.config.mass_kg * math.cos(pitch) - G, abs=1e-6)


def test_imu_feels_the_ground_contact() -> None:
    """Resting disarmed on a static floor: the contact force holds the weight, so the
    accelerometer reads +g, not the free-fall zero."""
    space = pymunk.Space()
    space.gravity = (0.0, -G)
    floor = pymunk.Segment(space.static_body, (-5.0, 0.0), (5.0, 0.0), 0.0)
    floor.friction = 1.0
    space.add(floor)
    v = Vehicle(quiet(armed_at_start=False, start_position_m=(0.0, 0.1)), space=space)
    v.step_to(1.0)
    readings = []
    for k in range(1, 101):
        v.step_to(1.0 + k * v.dt_s)
        readings.append(v.imu().specific_force_m_s2[2])
    assert sum(readings) / len(readings) == pytest.approx(G, rel=0.02)
    assert abs(v.velocity_m_s[2]) < 0.05


def test_imu_bias_and_noise_are_seeded() -> None:
    config = VehicleConfig(battery=STIFF_BATTERY)
    a, b, c = Vehicle(config, seed=7), Vehicle(config, seed=7), Vehicle(config, seed=8)
    assert a.attitude_bias_rad == b.attitude_bias_rad != c.attitude_bias_rad
    for bias in (*a.attitude_bias_rad, *c.attitude_bias_rad):
        assert 0.4 * math.pi / 180 <= abs(bias) <= 0.6 * math.pi / 180
    fixed = Vehicle(replace(config, imu=ImuConfig(attitude_bias_rad=(0.01, -0.02))))
    assert fixed.attitude_bias_rad == (0.01, -0.02)
    # Reading often or rarely does not change what is read.
    for k in range(1, 201):
        a.step_to(k * 0.001)
        a.imu()
    b.step_to(0.2)
    assert a.imu() == b.imu() and a.imu() is a.imu()
    c.step_to(0.2)
    assert c.imu() != a.imu()
    # The noise has the configured spread around the biased truth.
    pitch_errors, fz = [], []
    for k in range(1, 1001):
        b.step_to(0.2 + k * 0.001)
        sample = b.imu()
        pitch_errors.append(sample.pitch_rad - b.attitude_rad[1] - b.attitude_bias_rad[1])
        fz.append(sample.specific_force_m_s2[2])
    mean = sum(pitch_errors) / len(pitch_errors)
    std = math.sqrt(sum((e - mean) ** 2 for e in pitch_errors) / len(pitch_errors))
    assert abs(mean) < 3e-4 and std == pytest.approx(0.001, rel=0.1)
    fz_mean = sum(fz) / len(fz)
    fz_std = math.sqrt(sum((x - fz_mean) ** 2 for x in fz) / len(fz))
    assert fz_mean == pytest.approx(G, abs=0.01) and fz_std == pytest.approx(0.05, rel=0.1)


# ---------------------------------------------------------------------------- switch, signals

def test_manual_mode_ignores_sdk_commands() -> None:
    v = Vehicle(quiet(command_delay_steps=0, sdk_mode_at_start=False))
    z0 = v.position_m[2]
    v.command(cmd(90.0, pitch=0.3, roll=-0.2, yaw_rate=1.0))
    v.step_to(2.0)
    assert v.attitude_rad == (0.0, 0.0, 0.0)
    assert abs(v.position_m[2] - z0) < 1e-6
    assert v.signals()["autopilot.sdk_mode"] is False
    # The pilot hands back: the command sent in manual mode is stale, not applied; the
    # autopilot holds until a new command comes, which then applies.
    v.set_sdk_mode(True)
    v.step_to(3.0)
    assert abs(v.attitude_rad[1]) < 0.01 and abs(v.position_m[2] - z0) < 0.05
    v.command(cmd(90.0, pitch=0.3, roll=-0.2, yaw_rate=1.0))
    v.step_to(4.0)
    assert v.attitude_rad[1] > 0.25 and v.position_m[2] > z0 + 0.5


def test_the_pilot_brakes_and_holds_the_height_of_the_switch_with_a_payload() -> None:
    """In manual mode the pilot's hold stops a moving vehicle and wins back the height a
    carried payload (not in the bare vehicle's hover thrust) makes it lose."""
    v = Vehicle(quiet(command_delay_steps=0))
    payload = pymunk.Body(0.3, 1e-4)
    payload.position = v.body.position + (0.0, -0.3)
    joint = pymunk.PivotJoint(v.body, payload, v.body.position + (0.0, -0.3))
    v.space.add(payload, pymunk.Circle(payload, 0.02), joint)
    v.body.velocity = payload.velocity = (1.0, 0.0)
    v.command(cmd(90.0, pitch=0.3))  # what the onboard computer asks is ignored
    v.set_sdk_mode(False)
    x0, _, z0 = v.position_m
    v.step_to(4.0)
    assert abs(v.velocity_m_s[0]) < 0.1  # braked, within a second or so
    assert 0.5 < v.position_m[0] - x0 < 1.2  # it coasted on some before stopping
    assert z0 - 0.3 < v.position_m[2] < z0  # sank with the payload, winning it back
    v.step_to(15.0)
    assert abs(v.position_m[2] - z0) < 0.05  # the throttle trimmed: back at the height
    assert abs(v.velocity_m_s[0]) < 0.02 and abs(v.attitude_rad[1]) < 0.02


def test_signals_are_standard_and_typed() -> None:
    v = Vehicle(quiet())
    v.step_to(0.05)
    values = v.signals()
    assert tuple(values) == SIGNAL_NAMES
    for name, value in values.items():
        spec = STANDARD_SIGNALS[name]
        if spec.type is SignalType.BOOL:
            assert isinstance(value, bool)
        else:
            assert isinstance(value, float) and not isinstance(value, bool)
    assert values["pose.y"] == 0.0 and values["velocity.y"] == 0.0
    assert values["pose.z"] == pytest.approx(1.0, abs=1e-6)
    assert values["autopilot.armed"] is True


def test_step_to_takes_whole_steps() -> None:
    v = Vehicle(quiet())
    assert v.step_to(0.0105) == 10
    assert v.step_index == 10 and v.time_s == pytest.approx(0.010)
    assert v.step_to(0.0105) == 0
    assert v.step_to(0.011) == 1
    with pytest.raises(ValueError, match="step back"):
        v.step_to(0.005)


def test_same_seed_and_inputs_are_bit_identical() -> None:
    def run(seed: int) -> tuple[tuple[float, ...], object]:
        space = pymunk.Space()
        space.gravity = (0.0, -G)
        box = pymunk.Body(0.5, 0.01)
        box.position = (0.6, 0.9)
        space.add(box, pymunk.Poly.create_box(box, (0.1, 0.1)))
        space.add(pymunk.Segment(space.static_body, (-5.0, 0.0), (5.0, 0.0), 0.0))
        v = Vehicle(VehicleConfig(), seed=seed, space=space)
        for k in range(1, 101):
            u = hover_u(v) * (1.0 + 0.05 * math.sin(k * 0.3))
            v.command(cmd(u, pitch=0.1 * math.sin(k * 0.1), roll=0.05, yaw_rate=0.2))
            v.step_to(k * 0.02)
        return v.state_snapshot() + (box.position.x, box.position.y), v.imu()

    assert run(3) == run(3)
    assert run(3)[1] != run(4)[1]


@pytest.mark.parametrize("changes", [
    {"mass_kg": 0.0}, {"moment_kg_m2": -1.0}, {"kt_nominal_m_s2": math.inf},
    {"command_delay_steps": -1}, {"command_delay_steps": 1.5}, {"thrust_range": (50.0, 10.0)},
    {"max_tilt_command_rad": 2.0}, {"physics_rate_hz": 0.0}, {"size_m": (0.5,)},
])
def test_bad_config_is_refused(changes: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        replace(VehicleConfig(), **changes)  # type: ignore[arg-type]


def test_bad_battery_and_imu_config_is_refused() -> None:
    with pytest.raises(ValueError):
        BatteryConfig(cell_full_v=3.0)
    with pytest.raises(ValueError):
        BatteryConfig(cells=0)
    with pytest.raises(ValueError):
        ImuConfig(accel_noise_std_m_s2=-1.0)
    with pytest.raises(ValueError):
        ImuConfig(attitude_bias_rad=(0.1, math.nan))


def test_default_moment_is_the_box() -> None:
    cfg = VehicleConfig()
    assert cfg.moment == pytest.approx(2.9 * (0.65 ** 2 + 0.15 ** 2) / 12)
    v = Vehicle(cfg)
    assert v.body.mass == 2.9 and v.body.moment == pytest.approx(cfg.moment)
    assert Vehicle(replace(cfg, moment_kg_m2=0.2)).body.moment == pytest.approx(0.2)


def test_thrust_gain_estimator_recovers_the_true_gain() -> None:
    """The estimator of paper eq. 11-12 (aa §6.7), fed at the 20 ms mission rate from the
    noisy, biased IMU, converges to the vehicle's true kt (which sags with the battery)."""
    from missionlang.estimation.config import ThrustGainConfig
    from missionlang.estimation.thrust_gain import ThrustGainEstimator

    v = Vehicle(VehicleConfig(), seed=11)  # default 20-step (one 20 ms tick) command delay
    estimator = ThrustGainEstimator(ThrustGainConfig(kt_initial=0.16, delay_ticks=1))
    u = hover_u(v)
    for k in range(1, 501):
        v.command(cmd(u))
        t = k * 0.02
        v.step_to(t)
        imu = v.imu()
        estimator.update(t, imu.roll_rad, imu.pitch_rad, imu.body_accel_m_s2)
        estimator.record_command(t, u)
    assert estimator.kt == pytest.approx(v.thrust_gain_m_s2, rel=0.01)
    assert v.thrust_gain_m_s2 < 0.18  # the pack sags under the hover current


def test_external_force_hook_acts_as_a_force_at_the_centre_of_mass() -> None:
    """``external_force`` (e.g. air drag) gets the step index and the velocity at the start of
    each step, and moves the vehicle as the same force applied by hand at its centre of mass
    (to rounding: it is added to the thrust in body axes)."""
    def drag(vx: float, vz: float) -> tuple[float, float]:
        return 1.5 - 0.3 * vx, -0.7 - 0.3 * vz

    hooked = Vehicle(quiet(start_position_m=(0.0, 5.0)))
    by_hand = Vehicle(quiet(start_position_m=(0.0, 5.0)))
    calls: list[tuple[int, float, float]] = []

    def hook(step: int, vx: float, vz: float) -> tuple[float, float]:
        calls.append((step, vx, vz))
        return drag(vx, vz)

    hooked.external_force = hook
    for v in (hooked, by_hand):
        v.command(cmd(hover_u(v), pitch=0.1))
    for k in range(1500):
        if k == 700:
            for v in (hooked, by_hand):
                v.disarm()  # the force acts with the motors off too
        velocity = by_hand.body.velocity
        by_hand.body.apply_force_at_world_point(drag(velocity.x, velocity.y),
                                                by_hand.body.position)
        expected_call = (k, hooked.body.velocity.x, hooked.body.velocity.y)
        for v in (hooked, by_hand):
            v.before_physics_step()
            v.space.step(v.dt_s)
            v.after_physics_step()
        assert calls[-1] == expected_call
    assert len(calls) == 1500
    assert hooked.position_m == pytest.approx(by_hand.position_m, abs=1e-9)
    assert hooked.velocity_m_s == pytest.approx(by_hand.velocity_m_s, abs=1e-9)
    assert hooked.attitude_rad == pytest.approx(by_hand.attitude_rad, abs=1e-9)


def test_acceleration_is_the_velocity_change_of_the_last_step() -> None:
    """The step's velocity change is read when the IMU is (not every step): the same value
    as the body's velocities around the step."""
    v = Vehicle(quiet(command_delay_steps=0))
    v.command(cmd(hover_u(v) * 1.3, pitch=0.15))
    v.step_to(0.5)
    before = v.body.velocity
    v.step_to(0.501)
    after = v.body.velocity
    ax, _, az = v.acceleration_m_s2
    inv_dt = 1.0 / v.dt_s
    assert (ax, az) == ((after.x - before.x) * inv_dt, (after.y - before.y) * inv_dt)
    assert v.imu() is v.imu()  # one sample per step
    v.step_to(0.502)
    assert v.acceleration_m_s2 != (ax, 0.0, az)


def test_noise_stream_is_numpys_default_rng_of_the_words() -> None:
    import numpy as np

    from missionlang.sim.vehicle import _stream
    for words in ((0, 1, 0), (7, 1, 123456), (2**32 - 1, 1, 2**32 - 1), (5, 1, 2**32 + 3)):
        assert np.array_equal(_stream(*words).standard_normal(9),
                              np.random.default_rng(list(words)).standard_normal(9))


def test_body_access_direct_calls_agree_with_pymunk_properties() -> None:
    """The per-step reads and writes (one Chipmunk call each) give what pymunk's public
    properties give, and the fallback to those properties behaves the same."""
    from missionlang.sim import _body_access as ba

    direct = ba._direct()
    assert direct is not None and ba.FAST  # this pymunk exposes its cffi module
    for table in (direct, ba._public()):
        handle, get_v, get_a, get_w, get_t, set_t, apply_local = table
        space = pymunk.Space()
        space.gravity = (0.0, -9.81)
        body = pymunk.Body(1.3, 0.02)
        body.position, body.angle = (0.4, 1.2), 0.3
        body.velocity, body.angular_velocity = (0.7, -0.2), 0.05
        space.add(body, pymunk.Poly.create_box(body, (0.3, 0.1)))
        h = handle(body)
        v = get_v(h)
        assert (v.x, v.y) == (body.velocity.x, body.velocity.y)
        assert (get_a(h), get_w(h)) == (body.angle, body.angular_velocity)
        set_t(h, 0.25)
        assert get_t(h) == body.torque == 0.25
        apply_local(h, (1.0, 2.0), (0.0, 0.0))
        rotated = body.rotation_vector
        expected = (rotated.x * 1.0 - rotated.y * 2.0, rotated.y * 1.0 + rotated.x * 2.0)
        assert body.force.x == pytest.approx(expected[0], abs=1e-12)
        assert body.force.y == pytest.approx(expected[1], abs=1e-12)


def test_imu_noise_is_a_function_of_seed_and_step_across_blocks() -> None:
    """Step k's nine normals are row k mod B of block k // B's stream, whichever steps were
    read before (here across block boundaries, read every step or once)."""
    import numpy as np

    from missionlang.sim.vehicle import IMU_NOISE_BLOCK_STEPS, _stream
    cfg = VehicleConfig(battery=STIFF_BATTERY, imu=ImuConfig(attitude_bias_rad=(0.0, 0.0)))
    often, rarely = Vehicle(cfg, seed=11), Vehicle(cfg, seed=11)
    n = IMU_NOISE_BLOCK_STEPS
    for k in range(n - 3, 2 * n + 4):
        often.step_to(k * often.dt_s)
        often.imu()
    for k in (n - 1, n, 2 * n + 3):  # jumps over whole blocks
        rarely.step_to(k * rarely.dt_s)
        rarely.imu()
    assert rarely.imu() == often.imu()
    often.step_to((3 * n + 17) * often.dt_s)
    rarely.step_to((3 * n + 17) * rarely.dt_s)
    sample = rarely.imu()
    assert sample == often.imu()
    row = _stream(11, 3, 3).standard_normal((n, 9))[17]
    sa = cfg.imu.accel_noise_std_m_s2
    v = rarely
    ax, _, az = v.acceleration_m_s2
    pitch = v.attitude_rad[1]
    true_fx = math.cos(pitch) * ax - math.sin(pitch) * (az + 9.81)
    assert sample.specific_force_m_s2[0] == pytest.approx(true_fx + sa * row[0], abs=1e-12)
    assert sample.pitch_rad == pytest.approx(pitch + cfg.imu.attitude_noise_std_rad * row[4],
                                             abs=1e-15)
    assert np.isfinite(row).all()


def _falling_box_space() -> tuple[pymunk.Space, pymunk.Body]:
    space = pymunk.Space()
    space.gravity = (0.0, -9.81)
    ground = pymunk.Segment(space.static_body, (-2.0, 0.0), (2.0, 0.0), 0.01)
    ground.friction = 0.8
    body = pymunk.Body(1.0, 0.01)
    body.position, body.angle, body.angular_velocity = (0.0, 0.2), 0.3, 1.0
    box = pymunk.Poly.create_box(body, (0.2, 0.1))
    box.friction, box.collision_type = 0.8, 7
    space.add(ground, body, box)
    return space, body


def test_space_stepper_steps_as_space_step_and_keeps_pymunks_bookkeeping() -> None:
    """Bit for bit the same motion (a box falling onto the ground and settling), and with a
    collision handler in the space it is pymunk's own step, so callbacks and what they queue
    behave as pymunk documents."""
    from missionlang.sim._body_access import space_stepper

    plain, plain_body = _falling_box_space()
    fast, fast_body = _falling_box_space()
    step = space_stepper(fast)
    for _ in range(600):
        plain.step(0.001)
        step(0.001)
    assert (fast_body.position, fast_body.angle, fast_body.velocity) == (
        plain_body.position, plain_body.angle, plain_body.velocity)
    assert fast_body.position.y < 0.1  # it fell and lies on the ground
    # A handler that queues a post-step callback: it runs after the step, as with space.step.
    ran: list[int] = []
    fast.on_collision(7, None, post_solve=lambda arb, space, data: space.add_post_step_callback(
        lambda *args: ran.append(1), "once"))
    step(0.001)
    assert ran == [1] and not fast._post_step_callbacks
    # Adding a body from outside a step, then stepping: the new body is checked and moves.
    extra = pymunk.Body(0.5, 0.01)
    extra.position = (1.0, 1.0)
    fast.add(extra, pymunk.Circle(extra, 0.05))
    step(0.01)
    step(0.01)  # (Chipmunk moves a body by the velocity it had before the step)
    assert extra.position.y < 1.0 and extra.velocity.y < 0.0
