"""2-DoF planar arm: kinematics round trips, the Jacobian against finite differences, and the
Cartesian controller in an Euler integration loop that must never break a limit."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from missionlang.control.arm import (
    ArmCommand,
    ArmConfig,
    ArmControllerConfig,
    CartesianArmController,
    PlanarArm,
    UnreachableTargetError,
)

Vec = npt.NDArray[np.float64]
DT_S = 0.02  # arm controller timer, aa §7.1 (arm_controller_timer_duration 20 ms)
ARM = PlanarArm()


def _random_reachable(rng: np.random.Generator, n: int, arm: PlanarArm = ARM) -> Vec:
    """Points uniformly spread over the annulus (away from its two edges by 1 mm)."""
    radius = np.sqrt(rng.uniform((arm.min_reach_m + 1e-3) ** 2, (arm.max_reach_m - 1e-3) ** 2,
                                 n))
    angle = rng.uniform(-math.pi, math.pi, n)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


@pytest.mark.parametrize("elbow_up", [True, False], ids=["elbow_up", "elbow_down"])
def test_forward_of_inverse_is_the_identity(elbow_up: bool) -> None:
    rng = np.random.default_rng(1)
    for point in _random_reachable(rng, 500):
        q = ARM.inverse(point, elbow_up=elbow_up)
        assert ARM.forward(q) == pytest.approx(point, abs=1e-12)
        assert (q[1] <= 0.0) if elbow_up else (q[1] >= 0.0)
        elbow = ARM.elbow(q)
        # elbow up: the elbow is counterclockwise of (to the left of) the shoulder-hand line
        cross = point[0] * elbow[1] - point[1] * elbow[0]
        assert (cross >= -1e-12) if elbow_up else (cross <= 1e-12)


def test_inverse_of_forward_recovers_the_angles() -> None:
    rng = np.random.default_rng(2)
    for q1, q2 in zip(rng.uniform(-math.pi, math.pi, 300), rng.uniform(-3.0, 3.0, 300),
                      strict=True):
        if abs(math.sin(q2)) < 1e-3:
            continue
        q = ARM.inverse(ARM.forward([q1, q2]), elbow_up=q2 < 0.0)
        assert q == pytest.approx([math.remainder(q1, 2 * math.pi), q2], abs=1e-9)


def test_boundary_and_unreachable_targets() -> None:
    assert ARM.inverse([ARM.max_reach_m, 0.0]) == pytest.approx([0.0, 0.0], abs=1e-7)
    assert ARM.inverse([0.0, ARM.min_reach_m], elbow_up=False) == pytest.approx(
        [-math.pi / 2, math.pi], abs=1e-7)
    for target in ([0.6, 0.0], [0.0, 0.02], [0.0, 0.0]):
        assert not ARM.is_reachable(target)
        with pytest.raises(UnreachableTargetError, match="the arm reaches from 0.041 m to "
                                                         "0.551 m") as info:
            ARM.inverse(target)
        assert info.value.distance_m == pytest.approx(float(np.linalg.norm(target)))
        assert isinstance(info.value, ValueError)


def test_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(3)
    h = 1e-6
    for q in rng.uniform(-math.pi, math.pi, size=(100, 2)):
        numeric = np.column_stack([
            (ARM.forward(q + h * e) - ARM.forward(q - h * e)) / (2 * h) for e in np.eye(2)])
        assert ARM.jacobian(q) == pytest.approx(numeric, abs=1e-8)
        assert abs(np.linalg.det(ARM.jacobian(q))) == pytest.approx(ARM.manipulability(q))
    assert ARM.manipulability([0.4, 0.0]) == 0.0


def _simulate(controller: CartesianArmController, q0: Vec, target: Vec, duration_s: float
              ) -> tuple[Vec, list[ArmCommand]]:
    arm = controller.arm
    controller.reset()
    q = np.array(q0, dtype=np.float64)
    commands = []
    for k in range(round(duration_s / DT_S)):
        cmd = controller.update(k * DT_S, q, target)
        qdot = cmd.joint_velocity_rad_s
        assert np.all(np.abs(qdot) <= arm.max_joint_speed_rad_s + 1e-12), "speed limit"
        q = q + DT_S * qdot
        assert np.all(q >= arm.joint_min_rad - 1e-12), "joint limit"
        assert np.all(q <= arm.joint_max_rad + 1e-12), "joint limit"
        commands.append(cmd)
    return q, commands


def test_controller_converges_to_random_targets_within_limits() -> None:
    rng = np.random.default_rng(4)
    controller = CartesianArmController()
    for _ in range(40):
        q0 = np.array([rng.uniform(-1.2, 1.2), rng.uniform(-2.5, 2.5)])
        if abs(math.sin(q0[1])) < 0.2:
            continue
        # a target the arm reaches without swinging the shoulder through the +/-pi stop
        q_goal = np.array([rng.uniform(-1.2, 1.2), math.copysign(rng.uniform(0.3, 2.5), q0[1])])
        target = ARM.forward(q_goal)
        q, commands = _simulate(controller, q0, target, 15.0)
        assert np.linalg.norm(ARM.forward(q) - target) < 1e-4
        assert commands[-1].converged and commands[-1].target_reachable


def test_tight_limits_are_never_exceeded() -> None:
    arm = PlanarArm(ArmConfig(joint_min_rad=(-0.5, 0.2), joint_max_rad=(0.5, 1.5),
                              max_joint_speed_rad_s=(0.3, 0.2)))
    controller = CartesianArmController(arm)
    target = arm.forward([1.2, 0.1])  # outside both joint ranges: the arm must stop at them
    q, commands = _simulate(controller, np.array([0.0, 1.0]), target, 10.0)
    assert q[0] == pytest.approx(0.5, abs=1e-3)
    assert any(c.limited for c in commands)
    assert not commands[-1].converged


def test_controller_leaves_the_stretched_singularity() -> None:
    controller = CartesianArmController()
    target = np.array([0.3, 0.1])  # nearer the shoulder: the blocked radial direction
    q, commands = _simulate(controller, np.array([0.2, 0.0]), target, 15.0)
    assert np.linalg.norm(ARM.forward(q) - target) < 1e-4
    assert q[1] < 0.0  # it bent the preferred way (elbow up)
    down = CartesianArmController(config=ArmControllerConfig(elbow_up=False))
    q, _ = _simulate(down, np.array([0.2, 0.0]), target, 15.0)
    assert q[1] > 0.0


def test_controller_unfolds_from_the_elbow_stop() -> None:
    controller = CartesianArmController()
    target = ARM.forward([0.3, -1.0])
    q, _ = _simulate(controller, np.array([0.0, -(math.pi - 0.05)]), target, 15.0)
    assert np.linalg.norm(ARM.forward(q) - target) < 1e-4


def test_unreachable_target_points_the_arm_at_it() -> None:
    controller = CartesianArmController()
    target = np.array([0.0, 1.0])
    q, commands = _simulate(controller, np.array([0.0, -1.0]), target, 15.0)
    assert not commands[-1].target_reachable and not commands[-1].converged
    tip = ARM.forward(q)
    assert tip / np.linalg.norm(tip) == pytest.approx([0.0, 1.0], abs=1e-3)
    assert np.linalg.norm(tip) == pytest.approx(ARM.max_reach_m - 1e-3, abs=2e-3)
    assert np.abs(commands[-1].joint_velocity_rad_s).max() < 0.05  # it settles, no chatter


@pytest.mark.parametrize("make, message", [
    (lambda: ArmConfig(link_lengths_m=(0.0, 0.3)), "link_lengths_m\\[0\\] must be"),
    (lambda: ArmConfig(joint_min_rad=(1.0, -1.0), joint_max_rad=(0.0, 1.0)),
     "joint 1: joint_min_rad"),
    (lambda: ArmConfig(max_joint_speed_rad_s=(0.7, float("nan"))), "two finite numbers"),
    (lambda: ArmControllerConfig(gain_per_s=-1.0), "gain_per_s must be"),
    (lambda: ArmControllerConfig(damping_m=-0.1), "damping_m must be"),
    (lambda: ArmControllerConfig(singular_sin=1.0), "singular_sin must be below 1"),
    (lambda: ARM.forward([0.0, float("nan")]), "joint_angles_rad must be finite"),
    (lambda: ARM.inverse([0.1, 0.2, 0.3]), "shape \\(2,\\)"),
    (lambda: CartesianArmController().update(float("inf"), [0, 0], [0.3, 0]), "t_s must be"),
])
def test_invalid_arm_settings_and_inputs_raise(make: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()  # type: ignore[operator]


def test_time_must_not_go_backwards() -> None:
    controller = CartesianArmController()
    controller.update(1.0, [0.0, 1.0], [0.3, 0.1])
    with pytest.raises(ValueError, match="time went backwards"):
        controller.update(0.5, [0.0, 1.0], [0.3, 0.1])
