"""The acceleration-based controller against the paper's equations (section III-A, eq. 1-6, 10):
the eq. 2 round trip, saturation of feedback, tilt, thrust and yaw rate, closed-loop tracking
in a double-integrator simulation written here, and the feed-forward through the autopilot's
second-order attitude response."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest

from missionlang.control.acceleration import (
    AccelerationController,
    AttitudeResponse,
    Controller,
    RPYTCommand,
    TrackingReference,
    VehicleState,
    attitude_feedforward,
    rotation_zyx,
    rpyt_from_acceleration,
    wrap_angle_rad,
)
from missionlang.control.config import GRAVITY_M_S2, AccelerationControllerConfig
from missionlang.control.trajectory import rest_to_rest

G = np.array([0.0, 0.0, -GRAVITY_M_S2])
E3 = np.array([0.0, 0.0, 1.0])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _eq2(roll: float, pitch: float, yaw: float, thrust_m_s2: float) -> np.ndarray:
    """Paper eq. 2 in the physical convention: a = R_z(ψ) R_y(θ) R_x(φ) e3 u_t + g."""
    return _rz(yaw) @ _ry(pitch) @ _rx(roll) @ E3 * thrust_m_s2 + G


def _achieved(cmd: RPYTCommand, yaw: float) -> np.ndarray:
    return _eq2(cmd.roll_rad, cmd.pitch_rad, yaw, cmd.thrust_m_s2)


def _tilt_rad(cmd: RPYTCommand) -> float:
    return math.acos(math.cos(cmd.roll_rad) * math.cos(cmd.pitch_rad))


# ---- eq. 2-5 ---------------------------------------------------------------------------------

def test_round_trip_through_eq2_for_random_accelerations_up_to_30_degrees() -> None:
    rng = np.random.default_rng(20240604)
    n_cases = 600
    tilt = rng.uniform(0.0, math.radians(30.0), n_cases)
    azimuth = rng.uniform(-math.pi, math.pi, n_cases)
    thrust = rng.uniform(1.0, 30.0, n_cases)
    yaw = rng.uniform(-math.pi, math.pi, n_cases)
    worst = 0.0
    for i in range(n_cases):
        n = np.array([math.sin(tilt[i]) * math.cos(azimuth[i]),
                      math.sin(tilt[i]) * math.sin(azimuth[i]), math.cos(tilt[i])])
        a_d = thrust[i] * n + G
        roll, pitch, u_t = rpyt_from_acceleration(a_d.tolist(), float(yaw[i]))
        worst = max(worst, float(np.max(np.abs(_eq2(roll, pitch, float(yaw[i]), u_t) - a_d))))
        assert u_t == pytest.approx(thrust[i], rel=1e-12)
        # the tilt of R e3 from vertical is the tilt asked for, whatever the yaw
        assert math.acos(math.cos(roll) * math.cos(pitch)) == pytest.approx(tilt[i], abs=1e-9)
    assert worst < 1e-9


def test_thrust_is_the_norm_of_a_d_minus_g_eq3() -> None:
    roll, pitch, thrust = rpyt_from_acceleration((0.0, 0.0, 0.0), 0.7)
    assert (roll, pitch, thrust) == (0.0, 0.0, GRAVITY_M_S2)  # hover: level, u_t = 9.81
    _, _, thrust = rpyt_from_acceleration((3.0, 0.0, 4.0 - GRAVITY_M_S2), 0.0)
    assert thrust == pytest.approx(5.0, rel=1e-15)


def test_signs_match_the_zyx_convention() -> None:
    # Accelerating towards +x at yaw 0 pitches nose down (positive pitch about y);
    # towards +y rolls negative (right-handed rotation about x takes e3 towards −y).
    _, pitch, _ = rpyt_from_acceleration((1.0, 0.0, 0.0), 0.0)
    roll, _, _ = rpyt_from_acceleration((0.0, 1.0, 0.0), 0.0)
    assert pitch > 0 and roll < 0
    # At yaw 90 deg, +y is the body's forward axis: pitch, no roll.
    roll, pitch, _ = rpyt_from_acceleration((0.0, 1.0, 0.0), math.pi / 2)
    assert roll == pytest.approx(0.0, abs=1e-15) and pitch > 0


def test_rotation_zyx_equals_the_product_of_elementary_rotations() -> None:
    rng = np.random.default_rng(7)
    for roll, pitch, yaw in rng.uniform(-math.pi, math.pi, (50, 3)):
        expected = _rz(yaw) @ _ry(pitch) @ _rx(roll)
        assert np.allclose(np.array(rotation_zyx(roll, pitch, yaw)), expected, atol=1e-15)


def test_free_fall_has_no_thrust_direction() -> None:
    with pytest.raises(ValueError, match="free fall"):
        rpyt_from_acceleration((0.0, 0.0, -GRAVITY_M_S2), 0.0)


@pytest.mark.parametrize(("angle", "wrapped"), [
    (0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi / 2, -math.pi / 2),
    (-7.0, -7.0 + 2 * math.pi), (6.2, 6.2 - 2 * math.pi)])
def test_wrap_angle(angle: float, wrapped: float) -> None:
    assert wrap_angle_rad(angle) == pytest.approx(wrapped, abs=1e-12)


# ---- the controller ----------------------------------------------------------------------------

def _state(p: tuple[float, float, float] = (0.0, 0.0, 0.0),
           v: tuple[float, float, float] = (0.0, 0.0, 0.0), yaw: float = 0.0,
           kt: float | None = None) -> VehicleState:
    return VehicleState(position_m=p, velocity_m_s=v, yaw_rad=yaw, thrust_gain_m_s2=kt)


def test_controller_implements_the_protocol() -> None:
    assert isinstance(AccelerationController(), Controller)


def test_unsaturated_command_is_eq1_then_eq3_to_5_then_eq10() -> None:
    config = AccelerationControllerConfig()
    ctrl = AccelerationController(config)
    state = _state((0.1, -0.2, 1.0), (0.05, 0.02, -0.01), yaw=0.4)
    ref = TrackingReference((0.2, -0.1, 1.05), (0.1, 0.0, 0.0), (0.3, -0.2, 0.1), 0.5, 0.05)
    cmd = ctrl.update(0.0, state, ref)
    kp = np.array([config.position_gain_xy_per_s2] * 2 + [config.position_gain_z_per_s2])
    kd = np.array([config.velocity_gain_xy_per_s] * 2 + [config.velocity_gain_z_per_s])
    a_fb = (kp * (np.array(ref.position_m) - state.position_m)
            + kd * (np.array(ref.velocity_m_s) - state.velocity_m_s))
    assert np.linalg.norm(a_fb) < config.max_feedback_acc_m_s2  # the case is unsaturated
    a_d = a_fb + ref.acceleration_m_s2
    roll, pitch, thrust = rpyt_from_acceleration(a_d.tolist(), state.yaw_rad)
    assert cmd.roll_rad == pytest.approx(roll, abs=1e-14)
    assert cmd.pitch_rad == pytest.approx(pitch, abs=1e-14)
    assert cmd.thrust_m_s2 == pytest.approx(thrust, rel=1e-14)
    assert cmd.thrust_normalised == pytest.approx(thrust / config.thrust_gain_m_s2, rel=1e-14)
    assert np.allclose(_achieved(cmd, state.yaw_rad), a_d, atol=1e-12)
    # eq. 6 with the sign that turns towards the reference
    assert cmd.yaw_rate_rad_s == pytest.approx(config.yaw_gain_per_s * (0.5 - 0.4) + 0.05)


def test_feedback_is_limited_in_norm_but_feed_forward_is_not() -> None:
    config = AccelerationControllerConfig()
    ctrl = AccelerationController(config)
    ref = TrackingReference((100.0, 0.0, 0.0), acceleration_m_s2=(0.0, 0.5, 0.0))
    cmd = ctrl.update(0.0, _state(), ref)
    a = _achieved(cmd, 0.0)
    assert a == pytest.approx([config.max_feedback_acc_m_s2, 0.5, 0.0], abs=1e-12)


def test_tilt_is_limited_keeping_altitude_and_heading_of_the_request() -> None:
    config = AccelerationControllerConfig()
    ctrl = AccelerationController(config)
    rng = np.random.default_rng(3)
    for _ in range(50):
        yaw = float(rng.uniform(-math.pi, math.pi))
        azimuth = float(rng.uniform(-math.pi, math.pi))
        a_r = (20.0 * math.cos(azimuth), 20.0 * math.sin(azimuth), 0.0)
        cmd = ctrl.update(0.0, _state(yaw=yaw), TrackingReference((0.0, 0.0, 0.0),
                                                                  acceleration_m_s2=a_r))
        assert _tilt_rad(cmd) == pytest.approx(config.max_tilt_rad, abs=1e-12)
        assert abs(cmd.roll_rad) <= config.max_tilt_rad + 1e-12
        assert abs(cmd.pitch_rad) <= config.max_tilt_rad + 1e-12
        a = _achieved(cmd, yaw)
        assert a[2] == pytest.approx(0.0, abs=1e-12)  # vertical kept: no altitude loss
        assert math.atan2(a[1], a[0]) == pytest.approx(azimuth, abs=1e-12)
        assert math.hypot(a[0], a[1]) == pytest.approx(
            GRAVITY_M_S2 * math.tan(config.max_tilt_rad), rel=1e-12)


@pytest.mark.parametrize(("a_r_z", "expected_normalised"), [
    (50.0, 100.0),                   # above the maximum: clamped at max_thrust
    (-GRAVITY_M_S2 + 0.5, 10.0),     # 0.5 m/s² / 0.21 = 2.4 < min_thrust
    (-30.0, 10.0),                   # faster than free fall: level, minimum thrust
])
def test_thrust_is_clamped_in_normalised_units(a_r_z: float, expected_normalised: float) -> None:
    config = AccelerationControllerConfig()
    cmd = AccelerationController(config).update(
        0.0, _state(), TrackingReference((0.0, 0.0, 0.0), acceleration_m_s2=(0.0, 0.0, a_r_z)))
    assert cmd.thrust_normalised == expected_normalised
    assert cmd.thrust_m_s2 == pytest.approx(expected_normalised * config.thrust_gain_m_s2)
    assert cmd.roll_rad == 0.0 and cmd.pitch_rad == 0.0


def test_a_request_to_fall_with_a_lateral_part_stays_within_the_tilt_limit() -> None:
    config = AccelerationControllerConfig()
    cmd = AccelerationController(config).update(
        0.0, _state(), TrackingReference((0.0, 0.0, 0.0), acceleration_m_s2=(3.0, 0.0, -25.0)))
    assert _tilt_rad(cmd) <= config.max_tilt_rad + 1e-12
    assert cmd.thrust_normalised == config.min_thrust_normalised


def test_thrust_gain_from_the_state_overrides_the_config() -> None:
    ctrl = AccelerationController()
    hover = TrackingReference((0.0, 0.0, 0.0))
    assert ctrl.update(0.0, _state(kt=0.1), hover).thrust_normalised == pytest.approx(98.1)
    assert ctrl.update(0.0, _state(), hover).thrust_normalised == pytest.approx(9.81 / 0.21)
    with pytest.raises(ValueError, match="thrust_gain_m_s2 must be positive"):
        ctrl.update(0.0, _state(kt=0.0), hover)


def test_yaw_rate_wraps_the_error_and_is_clamped() -> None:
    config = AccelerationControllerConfig()
    ctrl = AccelerationController(config)
    cmd = ctrl.update(0.0, _state(yaw=3.1), TrackingReference((0.0, 0.0, 0.0), yaw_rad=-3.1))
    assert cmd.yaw_rate_rad_s == pytest.approx(config.yaw_gain_per_s * (2 * math.pi - 6.2))
    cmd = ctrl.update(0.0, _state(), TrackingReference((0.0, 0.0, 0.0), yaw_rate_rad_s=10.0))
    assert cmd.yaw_rate_rad_s == config.max_yaw_rate_rad_s
    cmd = ctrl.update(0.0, _state(), TrackingReference((0.0, 0.0, 0.0), yaw_rate_rad_s=-10.0))
    assert cmd.yaw_rate_rad_s == -config.max_yaw_rate_rad_s


def test_update_accepts_numpy_vectors_and_references_from_a_sample() -> None:
    ctrl = AccelerationController()
    traj = rest_to_rest([0.0, 0.0, 1.0], [1.0, 2.0, 1.5], 6.0)
    ref = TrackingReference.from_sample(traj.sample(2.0), yaw_rad=0.3)
    assert all(type(x) is float for x in ref.position_m + ref.velocity_m_s)
    plain = ctrl.update(2.0, _state((0.1, 0.1, 1.0)), ref)
    # duck-typed: anything that unpacks into three numbers works, numpy arrays included
    arrays = ctrl.update(2.0, VehicleState(np.array([0.1, 0.1, 1.0]), np.zeros(3), 0.0), ref)
    assert dataclasses.astuple(arrays) == pytest.approx(dataclasses.astuple(plain), abs=1e-15)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"position_gain_xy_per_s2": 0.0}, "position_gain_xy_per_s2 must be positive"),
    ({"velocity_gain_z_per_s": -1.0}, "velocity_gain_z_per_s must be positive"),
    ({"max_tilt_rad": math.pi / 2}, "max_tilt_rad must be in"),
    ({"max_tilt_rad": 0.0}, "max_tilt_rad must be in"),
    ({"min_thrust_normalised": 80.0, "max_thrust_normalised": 80.0}, "thrust range"),
    ({"thrust_gain_m_s2": math.nan}, "thrust_gain_m_s2 must be positive and finite"),
    ({"max_feedback_acc_m_s2": math.inf}, "max_feedback_acc_m_s2 must be positive and finite"),
])
def test_invalid_controller_config_is_refused(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        AccelerationControllerConfig(**kwargs)


def test_controller_config_defaults_are_the_deployed_matrice_values() -> None:
    c = AccelerationControllerConfig()
    assert (c.position_gain_xy_per_s2, c.position_gain_z_per_s2, c.yaw_gain_per_s) == (2.0, 1.0,
                                                                                        0.8)
    assert (c.velocity_gain_xy_per_s, c.velocity_gain_z_per_s) == (5.0, 7.0)
    assert (c.min_thrust_normalised, c.max_thrust_normalised) == (10.0, 100.0)
    assert (c.max_feedback_acc_m_s2, c.thrust_gain_m_s2, c.max_yaw_rate_rad_s) == (1.0, 0.21,
                                                                                   3.14)


# ---- closed loop ---------------------------------------------------------------------------------

def _simulate(ctrl: AccelerationController, reference_at: Callable[[float], TrackingReference],
              duration_s: float,
              kt_true: float, dt_s: float = 0.01,
              ) -> tuple[np.ndarray, np.ndarray, float, list[RPYTCommand], list[np.ndarray]]:
    """Point-mass (double-integrator) vehicle whose autopilot reaches the commanded roll and
    pitch at once and whose acceleration is eq. 10: a = k_t R e3 u + g; yaw integrates the
    commanded rate. Semi-implicit Euler. Returns the final p, v, yaw, commands and errors."""
    p, v, yaw = np.zeros(3), np.zeros(3), 0.0
    commands: list[RPYTCommand] = []
    errors: list[np.ndarray] = []
    steps = round(duration_s / dt_s)
    for k in range(steps):
        t = k * dt_s
        ref = reference_at(t)
        state = VehicleState((float(p[0]), float(p[1]), float(p[2])),
                             (float(v[0]), float(v[1]), float(v[2])), yaw,
                             thrust_gain_m_s2=kt_true)
        cmd = ctrl.update(t, state, ref)
        commands.append(cmd)
        errors.append(np.array(ref.position_m) - p)
        a = _eq2(cmd.roll_rad, cmd.pitch_rad, yaw, kt_true * cmd.thrust_normalised)
        v = v + a * dt_s
        p = p + v * dt_s
        yaw = wrap_angle_rad(yaw + cmd.yaw_rate_rad_s * dt_s)
    return p, v, yaw, commands, errors


@pytest.mark.parametrize(("config", "duration_s"), [
    (AccelerationControllerConfig(), 60.0),  # the deployed gains: the z loop is slow (pole −0.15)
    (AccelerationControllerConfig(position_gain_xy_per_s2=4.0, position_gain_z_per_s2=4.0,
                                  velocity_gain_xy_per_s=4.0, velocity_gain_z_per_s=4.0,
                                  max_feedback_acc_m_s2=3.0), 15.0),  # critically damped, 2 rad/s
], ids=["deployed-gains", "stiff-gains"])
def test_a_step_converges_in_a_double_integrator_simulation(
        config: AccelerationControllerConfig, duration_s: float) -> None:
    ctrl = AccelerationController(config)
    goal = (1.0, -0.5, 0.8)
    step = TrackingReference(goal, yaw_rad=1.0)
    p, v, yaw, commands, _ = _simulate(ctrl, lambda t: step, duration_s, kt_true=0.18)
    assert np.max(np.abs(p - goal)) < 5e-3
    assert np.max(np.abs(v)) < 5e-3
    assert yaw == pytest.approx(1.0, abs=1e-3)
    assert max(_tilt_rad(c) for c in commands) <= config.max_tilt_rad + 1e-12
    # the hover command at the end is g / k_t
    assert commands[-1].thrust_normalised == pytest.approx(GRAVITY_M_S2 / 0.18, rel=1e-3)


def test_feed_forward_tracks_a_rest_to_rest_reference_closely() -> None:
    traj = rest_to_rest([0.0, 0.0, 0.0], [1.0, 2.0, 0.5], 8.0)

    def reference_at(t: float) -> TrackingReference:
        return TrackingReference.from_sample(traj.sample(t))

    p, _, _, _, errors = _simulate(AccelerationController(), reference_at, 12.0, kt_true=0.2)
    assert max(float(np.max(np.abs(e))) for e in errors) < 5e-3
    assert np.max(np.abs(p - traj.goal)) < 5e-3


# ---- feed-forward through the attitude's response ------------------------------------------------

def test_attitude_feedforward_without_jerk_or_snap_is_the_acceleration() -> None:
    a = (0.3, -0.2, 0.5)
    assert attitude_feedforward(a, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.7,
                                AttitudeResponse()) == pytest.approx(a, abs=1e-15)


def test_attitude_feedforward_is_the_inverse_response_per_heading_axis() -> None:
    """Forward through pitch (K_d 7.0), left through roll (K_d 8.17), both K_p 16 (aa §6.9);
    z untouched (the thrust acts at once)."""
    r = AttitudeResponse()
    j, s = (1.0, 2.0, 3.0), (4.0, 5.0, 6.0)
    ff = attitude_feedforward((0.0, 0.0, 0.1), j, s, 0.0, r)
    assert ff == pytest.approx((7.0 / 16 * 1.0 + 4.0 / 16, 8.17 / 16 * 2.0 + 5.0 / 16, 0.1))
    # heading +y: world x is the vehicle's right, so it goes through roll
    ff = attitude_feedforward((0.0, 0.0, 0.0), j, s, math.pi / 2, r)
    assert ff == pytest.approx((8.17 / 16 * 1.0 + 4.0 / 16, 7.0 / 16 * 2.0 + 5.0 / 16, 0.0))


def test_attitude_feedforward_limits_the_lead_but_not_the_acceleration() -> None:
    ff = attitude_feedforward((1.0, 0.0, 0.0), (30.0, 40.0, 0.0), (0.0, 0.0, 0.0), 0.3,
                              AttitudeResponse(), max_lead_m_s2=2.0)
    lead = (ff[0] - 1.0, ff[1])
    assert math.hypot(*lead) == pytest.approx(2.0)


def test_attitude_feedforward_cancels_the_attitude_lag() -> None:
    """A degree-9 move flown through the second-order attitude response (in acceleration
    units, small angles): with the feed-forward the acceleration follows the reference's within
    0.1 % of its peak; commanding the bare reference acceleration, it is off by about its peak
    (the response lags the command by 2 zeta / omega_n, 0.44 s)."""
    r = AttitudeResponse()
    traj = rest_to_rest([0.0, 0.0, 0.0], [1.0, -0.5, 0.0], 3.0)
    dt, steps = 1e-3, 4000

    def worst(lead: bool) -> float:
        x, xd = np.zeros(2), np.zeros(2)  # the acceleration (tilt) per axis and its rate
        err = 0.0
        for k in range(steps):
            t = k * dt
            a = traj.sample(t)[2]
            cmd = (attitude_feedforward(tuple(a), tuple(traj.jerk(t)), tuple(traj.snap(t)),
                                        0.0, r) if lead else tuple(a))
            kp = np.array([r.kp_pitch_per_s2, r.kp_roll_per_s2])
            kd = np.array([r.kd_pitch_per_s, r.kd_roll_per_s])
            xd = xd + (kp * (np.array(cmd[:2]) - x) - kd * xd) * dt
            x = x + xd * dt
            err = max(err, float(np.max(np.abs(x - traj.sample(t + dt)[2][:2]))))
        return err

    peak = float(np.max(np.abs([traj.sample(k * 0.01)[2] for k in range(300)])))
    assert worst(lead=True) < 0.01 * peak
    assert worst(lead=False) > 0.1 * peak


@pytest.mark.parametrize("kwargs", [{"kp_pitch_per_s2": 0.0}, {"kd_roll_per_s": -1.0},
                                    {"delay_s": -0.01}, {"kp_roll_per_s2": math.nan}])
def test_invalid_attitude_response_is_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        AttitudeResponse(**kwargs)
