"""The pymunk arm (sim/arm_body.py): motors reach joint targets within speed and joint limits,
power off lets the arm sag, the Cartesian controller drives it, its reaction moves a free
parent, and runs are deterministic."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest

from missionlang.control.arm import ArmConfig, CartesianArmController, PlanarArm
from missionlang.sim.arm_body import ArmBody, ArmBodyConfig

DT_S = 0.001


def _scene(q0: tuple[float, float] = (0.0, 0.0), config: ArmBodyConfig | None = None,
           gravity: float = -9.81, kinematic: bool = True) -> tuple[pymunk.Space, pymunk.Body,
                                                                     ArmBody]:
    space = pymunk.Space()
    space.gravity = (0.0, gravity)
    floor = pymunk.Segment(space.static_body, (-3.0, 0.0), (3.0, 0.0), 0.0)
    space.add(floor)
    if kinematic:
        parent = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    else:
        parent = pymunk.Body(2.9, 0.108)
    parent.position = (0.0, 1.5)
    space.add(parent, pymunk.Poly.create_box(parent, (0.65, 0.15)))
    return space, parent, ArmBody(space, parent, config, initial_joint_angles_rad=q0)


def _drive(space: pymunk.Space, arm: ArmBody, target: np.ndarray, seconds: float,
           gain_per_s: float = 3.0) -> float:
    """Joint P law for ``seconds``; returns the largest joint speed seen after the first
    20 ms (the motors' start-up transient, when the iterative solver overshoots by ~10 %)."""
    fastest = 0.0
    for step in range(round(seconds / DT_S)):
        arm.set_joint_velocity(gain_per_s * (target - arm.joint_angles_rad()))
        space.step(DT_S)
        if step >= 20:
            fastest = max(fastest, float(np.max(np.abs(arm.joint_speeds_rad_s()))))
    return fastest


def test_initial_pose_matches_kinematics() -> None:
    _, _, arm = _scene((0.4, -0.7))
    assert arm.joint_angles_rad() == pytest.approx([0.4, -0.7], abs=1e-12)
    expected = PlanarArm(ArmConfig(link_lengths_m=(0.255, 0.296))).forward([0.4, -0.7])
    assert arm.end_effector_arm_frame_m() == pytest.approx(expected, abs=1e-12)
    # The arm's x axis points down from the mount 10 cm below the parent's centre.
    _, _, straight = _scene((0.0, 0.0))
    assert straight.end_effector_world_m() == pytest.approx((0.0, 1.5 - 0.10 - 0.551))


def test_motor_sign_follows_the_command() -> None:
    space, _, arm = _scene((0.5, 0.5), gravity=0.0)
    arm.set_joint_velocity([0.3, -0.2])
    for _ in range(200):
        space.step(DT_S)
    assert arm.joint_speeds_rad_s() == pytest.approx([0.3, -0.2], abs=1e-3)


def test_reaches_a_joint_target_without_exceeding_the_speed_limit() -> None:
    space, _, arm = _scene((0.0, 0.0))
    target = np.array([0.8, -1.2])
    fastest = _drive(space, arm, target, 4.0)
    assert arm.joint_angles_rad() == pytest.approx(target, abs=2e-3)
    assert fastest <= 0.7 + 0.01  # the 0.7 rad/s limit


def test_speed_command_is_clipped() -> None:
    _, _, arm = _scene()
    arm.set_joint_velocity([5.0, -5.0])
    assert arm.joint_velocity_command_rad_s == pytest.approx([0.7, -0.7])
    with pytest.raises(ValueError):
        arm.set_joint_velocity([math.nan, 0.0])


def test_joint_limits_stop_the_joints() -> None:
    config = ArmBodyConfig(joint_min_rad=(-0.4, -0.6), joint_max_rad=(0.5, 0.6))
    space, _, arm = _scene((0.0, 0.0), config)
    arm.set_joint_velocity([0.7, -0.7])
    for _ in range(3000):
        space.step(DT_S)
        q = arm.joint_angles_rad()
        assert q[0] <= 0.5 + 0.01 and q[1] >= -0.6 - 0.01
    assert arm.joint_angles_rad() == pytest.approx([0.5, -0.6], abs=0.01)


def test_power_off_makes_it_sag() -> None:
    space, _, arm = _scene((math.pi / 2, 0.0))  # stretched out horizontally
    z0 = arm.end_effector_world_m()[1]
    arm.set_joint_velocity([0.0, 0.0])
    for _ in range(500):
        space.step(DT_S)
    assert abs(arm.end_effector_world_m()[1] - z0) < 2e-3  # the motors hold it
    arm.set_power(False)
    assert not arm.powered
    for _ in range(500):
        space.step(DT_S)
    assert arm.end_effector_world_m()[1] < z0 - 0.1  # it falls under gravity
    arm.set_power(True)
    assert arm.motors[0].max_force == pytest.approx(3.0)


def test_cartesian_controller_drives_the_bodies() -> None:
    space, _, arm = _scene((0.3, -0.6))
    controller = CartesianArmController()
    target = np.array([0.35, 0.15])
    converged = False
    for step in range(6000):
        if step % 20 == 0:  # the 50 Hz arm timer
            command = controller.update(step * DT_S, arm.joint_angles_rad(), target)
            arm.set_joint_velocity(command.joint_velocity_rad_s)
            converged = command.converged
        space.step(DT_S)
    assert converged
    assert arm.end_effector_arm_frame_m() == pytest.approx(target, abs=0.02)


def test_reaction_moves_a_free_parent() -> None:
    space, parent, arm = _scene((0.0, 0.0), gravity=0.0, kinematic=False)
    arm.set_joint_velocity([0.7, 0.0])
    for _ in range(300):
        space.step(DT_S)
    # The shoulder motor's torque turns the vehicle the other way.
    assert parent.angular_velocity < -1e-3
    momentum = (parent.moment * parent.angular_velocity
                + sum(b.moment * b.angular_velocity + b.mass * (
                    (b.position - parent.position).cross(b.velocity))
                      for b in (arm.link1, arm.link2)))
    assert abs(momentum) < 1e-6  # no outside torque: angular momentum stays zero


def test_deterministic() -> None:
    def run() -> tuple[float, ...]:
        space, _, arm = _scene((0.2, 0.3))
        _drive(space, arm, np.array([1.0, -0.8]), 1.0)
        return (*arm.joint_angles_rad(), *arm.end_effector_world_m())

    assert run() == run()


@pytest.mark.parametrize("kwargs", [
    {"link_lengths_m": (0.2, -0.1)}, {"max_motor_torque_n_m": (0.0, 1.0)},
    {"joint_min_rad": (0.5, 0.0), "joint_max_rad": (0.1, 1.0)}, {"filter_group": 0},
])
def test_config_rejects_bad_values(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        ArmBodyConfig(**kwargs)  # type: ignore[arg-type]


def test_initial_pose_outside_limits_is_rejected() -> None:
    with pytest.raises(ValueError):
        _scene((0.0, 3.2))


def test_speed_clip_matches_numpy_on_every_input_kind() -> None:
    """set_joint_velocity's float fast path against the array formulation it replaced
    (np.array → reshape(-1) → shape and finiteness → np.clip), powered or not."""
    config = ArmBodyConfig(max_joint_speed_rad_s=(0.7, 0.4))
    _, _, arm = _scene(config=config)
    vmax = np.array(config.max_joint_speed_rad_s)
    rng = np.random.default_rng(11)
    values = [0.0, -0.0, 0.7, -0.7, 0.4, -0.4, 0.7 + 1e-16, 1e30, -1e-300]
    for k in range(3000):
        arm.set_power(k % 3 != 0)  # the command is stored and sent with the power off too
        pair = [float(rng.choice(values)) if rng.random() < 0.3 else float(rng.normal(0.0, 0.6))
                for _ in range(2)]
        value: object = [np.array(pair), tuple(pair), pair, np.array([pair]),
                         np.array(pair, dtype=np.float32), [int(round(pair[0])), pair[1]]][k % 6]
        want = np.clip(np.array(value, dtype=np.float64).reshape(-1), -vmax, vmax)
        arm.set_joint_velocity(value)  # type: ignore[arg-type]
        got = arm.joint_velocity_command_rad_s
        assert got.tolist() == want.tolist()
        assert [math.copysign(1.0, v) for v in got] == [math.copysign(1.0, v) for v in want]
        assert (arm.motors[0].rate, arm.motors[1].rate) == (-want[0], -want[1])
    for bad in ([math.nan, 0.0], (0.0, math.inf), np.array([0.1, -math.inf]), [0.1, 0.2, 0.3],
                np.zeros(3), 0.5):
        with pytest.raises(ValueError, match="joint_velocity_rad_s must be two finite numbers"):
            arm.set_joint_velocity(bad)  # type: ignore[arg-type]
