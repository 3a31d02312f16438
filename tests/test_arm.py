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


# --------------------------------------------------------------------------------------------
# The float fast path of CartesianArmController.update against the matrix formulation


def _reference_update(controller: CartesianArmController, q_in: object, target_in: object
                      ) -> dict[str, object]:
    """The controller's law written with numpy, as the class docstring states it (the
    implementation before the float fast path): forward kinematics, reachability, the nearest
    reachable point, v = K e saturated, qdot = J^T solve(J J^T + lambda^2 I, v), the escape
    nudge, the speed scaling and the joint-range clip."""
    cfg, arm = controller.config, controller.arm
    l1, l2 = arm.l1_m, arm.l2_m
    q = np.array(q_in, dtype=np.float64)
    target = np.array(target_in, dtype=np.float64)
    q1, q2 = q
    position = np.array([l1 * math.cos(q1) + l2 * math.cos(q1 + q2),
                         l1 * math.sin(q1) + l2 * math.sin(q1 + q2)])
    distance = float(np.linalg.norm(target))
    slack = 1e-12 * (l1 + l2)
    reachable = abs(l1 - l2) - slack <= distance <= l1 + l2 + slack
    low = min(abs(l1 - l2) + cfg.workspace_margin_m, l1 + l2)
    high = max(l1 + l2 - cfg.workspace_margin_m, low)
    clipped = min(max(distance, low), high)
    if clipped == distance:
        aim = target
    else:
        aim = (target / distance if distance > 0.0 else np.array([1.0, 0.0])) * clipped
    error = aim - position
    velocity = cfg.gain_per_s * error
    speed = float(np.linalg.norm(velocity))
    if speed > cfg.max_speed_m_s:
        velocity *= cfg.max_speed_m_s / speed
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    jac = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    sin_q2 = math.sin(q2)
    closeness = max(0.0, 1.0 - abs(sin_q2) / cfg.singular_sin)
    damping_sq = (cfg.damping_m ** 2) * (1.0 - (1.0 - closeness) ** 2)
    system = jac @ jac.T + damping_sq * np.eye(2)
    qdot = jac.T @ np.linalg.solve(system, velocity)
    if closeness > 0.0:
        reach = float(np.linalg.norm(position))
        radial_error = float(error @ position) / reach if reach > 0.0 else 0.0
        cos_q2 = math.cos(q2)
        if (cos_q2 > 0.0 and radial_error < 0.0) or (cos_q2 < 0.0 and radial_error > 0.0):
            if abs(sin_q2) > 1e-9:
                side = math.copysign(1.0, sin_q2)
            else:
                side = -1.0 if cfg.elbow_up else 1.0
            fade = min(1.0, abs(radial_error) / cfg.tolerance_m)
            qdot[1] += (side * math.copysign(1.0, cos_q2) * cfg.escape_speed_rad_s * closeness
                        * fade)
    limited = False
    ratio = float(np.max(np.abs(qdot) / arm.max_joint_speed_rad_s))
    if ratio > 1.0:
        qdot /= ratio
        limited = True
    vmax = arm.max_joint_speed_rad_s
    upper = np.clip(cfg.limit_gain_per_s * (arm.joint_max_rad - q), -vmax, vmax)
    lower = np.clip(cfg.limit_gain_per_s * (arm.joint_min_rad - q), -vmax, vmax)
    bounded = np.clip(qdot, lower, upper)
    limited = limited or bool(np.any(bounded != qdot))
    error_m = float(np.linalg.norm(target - position))
    return {"joint_velocity_rad_s": bounded, "position_m": position, "target_m": aim,
            "error_m": error_m, "converged": error_m <= cfg.tolerance_m,
            "target_reachable": reachable, "limited": limited,
            "condition": float(np.linalg.cond(system))}


_CONTROLLERS = [
    CartesianArmController(),
    CartesianArmController(config=ArmControllerConfig(elbow_up=False, gain_per_s=5.0)),
    CartesianArmController(  # tight joint and speed limits, links of equal length
        PlanarArm(ArmConfig(link_lengths_m=(0.3, 0.3), joint_min_rad=(-0.5, 0.2),
                            joint_max_rad=(0.5, 1.5), max_joint_speed_rad_s=(0.3, 0.2))),
        ArmControllerConfig(workspace_margin_m=0.0, max_speed_m_s=2.0, damping_m=0.1)),
    CartesianArmController(  # the sim's links, no damping (exact inverse off the singular)
        PlanarArm(ArmConfig(link_lengths_m=(0.30, 0.25))),
        ArmControllerConfig(damping_m=0.0, singular_sin=0.05, limit_gain_per_s=50.0)),
]


def _random_cases(rng: np.random.Generator, arm: PlanarArm, n: int
                  ) -> list[tuple[object, object]]:
    """Joint angles and targets: anywhere, near and at both singularities, on and beyond the
    joint limits; targets inside the annulus, on its edges, beyond it, at the shoulder, at the
    arm's own tip; as arrays, tuples and lists."""
    lo, hi = arm.joint_min_rad, arm.joint_max_rad
    cases: list[tuple[object, object]] = []
    for k in range(n):
        kind = k % 6
        q = rng.uniform(-math.pi, math.pi, 2)
        if kind == 1:  # near stretched or folded
            q[1] = rng.choice([0.0, math.pi, -math.pi]) + rng.choice([0.0, 1e-12, -1e-9, 1e-4,
                                                                      rng.uniform(-0.3, 0.3)])
        elif kind == 2:  # at, just inside or beyond a joint limit
            q = np.where(rng.random(2) < 0.5, lo, hi) + rng.choice([0.0, 1e-9, -1e-9, 0.05, -0.05],
                                                                   2)
        radius = rng.choice([
            rng.uniform(arm.min_reach_m, arm.max_reach_m), arm.min_reach_m, arm.max_reach_m,
            arm.max_reach_m * (1 + 1e-13), arm.max_reach_m - 1e-3, rng.uniform(0.0, 2.0),
            0.0, 1e-9])
        angle = rng.uniform(-math.pi, math.pi)
        target: object = np.array([radius * math.cos(angle), radius * math.sin(angle)])
        if kind == 3:  # the tip itself, or a hair from it
            target = arm.forward(q) + rng.choice([0.0, 1e-15, 1e-6, 0.01]) * rng.normal(size=2)
        joints: object = q
        if kind == 4:
            joints, target = tuple(q.tolist()), list(np.asarray(target).tolist())
        elif kind == 5:
            joints, target = q.tolist(), tuple(np.asarray(target).tolist())
        cases.append((joints, target))
    return cases


@pytest.mark.parametrize("index", range(len(_CONTROLLERS)))
def test_update_matches_the_matrix_formulation(index: int) -> None:
    controller = _CONTROLLERS[index]
    controller.reset()
    rng = np.random.default_rng(100 + index)
    cases = _random_cases(rng, controller.arm, 6000)
    same_bits = 0
    for k, (q, target) in enumerate(cases):
        # zero dt (the same time twice in a row) is allowed: the law is memoryless
        t_s = 0.02 * (k // 2)
        try:
            expected: dict[str, object] | None = _reference_update(controller, q, target)
        except np.linalg.LinAlgError:
            expected = None
        try:
            cmd = controller.update(t_s, q, target)
        except np.linalg.LinAlgError as error:
            assert str(error) == "Singular matrix"
            cmd = None
        vmax = controller.arm.max_joint_speed_rad_s
        if cmd is not None:  # the limits hold whatever the rounding
            assert np.all(np.abs(cmd.joint_velocity_rad_s) <= vmax)
        if expected is None or cmd is None \
                or float(expected["condition"]) > 1e13:  # type: ignore[arg-type]
            # Without damping at a singularity J J^T is singular: whether the elimination meets
            # an exact zero pivot (LinAlgError) or a round-off one (an answer that is all
            # round-off) depends on the rounding, and numpy's BLAS rounds differently (fused
            # multiply-adds). With damping this never happens.
            assert controller.config.damping_m == 0.0
            continue
        for name in ("joint_velocity_rad_s", "position_m", "target_m"):
            got, want = getattr(cmd, name), expected[name]
            assert isinstance(got, np.ndarray) and got.shape == (2,) and got.dtype == np.float64
            assert isinstance(want, np.ndarray)
            # relative to the vector's size (at least 0.1 rad/s or m: an error that has cancelled
            # to ~0 keeps the round-off of its terms); without damping next to a singularity
            # (cond(J J^T) up to 1e24 here) both answers are round-off, so there the bound
            # grows with the condition number
            scale = max(float(np.max(np.abs(want))), 0.1)
            rtol = max(1e-12, 1e-15 * float(expected["condition"]))  # type: ignore[arg-type]
            assert np.max(np.abs(got - want)) <= rtol * scale, (name, q, target, got, want)
        assert cmd.position_m.tolist() == expected["position_m"].tolist()  # the same formula
        assert cmd.error_m == pytest.approx(expected["error_m"], rel=1e-12, abs=1e-15)
        for name in ("converged", "target_reachable", "limited"):
            assert getattr(cmd, name) is expected[name], (name, q, target)
        same_bits += cmd.joint_velocity_rad_s.tolist() == \
            expected["joint_velocity_rad_s"].tolist()  # type: ignore[attr-defined]
    assert same_bits > 0


def test_update_exact_cases() -> None:
    """Hand-picked edges: stretched and folded exactly, the target at the shoulder (+x is the
    direction then), beyond the reach, on the arm's tip, against both joint stops."""
    controller = CartesianArmController()
    arm = controller.arm
    cases: list[tuple[list[float], list[float]]] = [
        ([0.0, 0.0], [0.3, 0.1]), ([0.7, 0.0], [0.0, 0.0]), ([0.0, 0.0], [1.0, 0.0]),
        ([0.3, math.pi - 0.05], [0.1, 0.4]), ([0.3, -(math.pi - 0.05)], [0.5, 0.0]),
        ([math.pi, 1.0], [-0.3, -0.3]), ([-math.pi, -1.0], [-0.3, 0.3]),
        ([0.2, -0.4], arm.forward([0.2, -0.4]).tolist()), ([0.0, 1.0], [0.0, 0.0]),
        ([0.0, 1.0], [0.0, 1e-300]), ([1.0, 2.0], [arm.max_reach_m, 0.0]),
        ([1.0, 2.0], [arm.min_reach_m, 0.0]), ([0.0, 0.0], [0.551, 0.0]),
    ]
    for t_s, (q, target) in enumerate(cases):
        expected = _reference_update(controller, q, target)
        cmd = controller.update(float(t_s), q, target)
        for name in ("joint_velocity_rad_s", "position_m", "target_m"):
            assert getattr(cmd, name) == pytest.approx(expected[name], rel=1e-12, abs=1e-13)
        for name in ("converged", "target_reachable", "limited"):
            assert getattr(cmd, name) is expected[name], (name, q, target)
    # at the shoulder: aim along +x at the inner edge plus the margin
    cmd = controller.update(100.0, [0.0, 1.0], [0.0, 0.0])
    assert cmd.target_m.tolist() == [arm.min_reach_m + 1e-3, 0.0]
    assert not cmd.target_reachable


def test_exactly_singular_without_damping_raises_as_numpy_does() -> None:
    controller = CartesianArmController(config=ArmControllerConfig(damping_m=0.0))
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        _reference_update(controller, [0.0, 0.0], [0.3, 0.1])
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        controller.update(0.0, [0.0, 0.0], [0.3, 0.1])


@pytest.mark.parametrize("value", [
    [0.1, float("nan")], (float("inf"), 0.0), np.array([0.0, -np.inf]), [0.1, 0.2, 0.3],
    np.zeros((2, 1)), np.array([0.1, 0.2], dtype=np.float32), [1, 2], ["a", 0.0], "ab", None,
    np.float64(1.0), [[0.1, 0.2]], (np.float64(0.1), 0.2), [True, 0.5],
])
def test_fast_input_checks_match_the_array_checks(value: object) -> None:
    """Every entry point takes the same inputs and raises the same messages as before the fast
    path, which converted with np.array, then checked the shape and finiteness."""

    def old_check(name: str) -> str | None:
        try:
            array = np.array(value, dtype=np.float64)
        except (TypeError, ValueError):
            return f"{name} must be a 2-vector of numbers, got {value!r}"
        if array.shape != (2,):
            return f"{name} must have shape (2,), got shape {array.shape}"
        if not np.all(np.isfinite(array)):
            return f"{name} must be finite, got {array.tolist()}"
        return None

    calls = [("joint_angles_rad", ARM.forward), ("joint_angles_rad", ARM.jacobian),
             ("joint_angles_rad", ARM.elbow), ("joint_angles_rad", ARM.manipulability),
             ("joint_angles_rad", ARM.within_limits), ("position_m", ARM.is_reachable),
             ("position_m", ARM.closest_reachable),
             ("joint_angles_rad", lambda v: CartesianArmController().update(0.0, v, [0.3, 0.0])),
             ("target_m", lambda v: CartesianArmController().update(0.0, [0.1, 0.2], v))]
    for name, call in calls:
        message = old_check(name)
        if message is None:
            call(value)
        else:
            with pytest.raises(ValueError) as info:
                call(value)
            assert str(info.value) == message


def test_public_kinematics_match_numpy() -> None:
    rng = np.random.default_rng(7)
    for _ in range(500):
        q = rng.uniform(-4.0, 4.0, 2)
        p = rng.uniform(-0.8, 0.8, 2) * rng.choice([1.0, 1e-3, 0.0])
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
        jac = np.array([[-ARM.l1_m * s1 - ARM.l2_m * s12, -ARM.l2_m * s12],
                        [ARM.l1_m * c1 + ARM.l2_m * c12, ARM.l2_m * c12]])
        assert ARM.jacobian(q).tolist() == jac.tolist()
        distance = float(np.linalg.norm(p))
        closest = ARM.closest_reachable(p, 0.01)
        assert isinstance(closest, np.ndarray) and closest.shape == (2,)
        low, high = ARM.min_reach_m + 0.01, ARM.max_reach_m - 0.01
        if low <= distance <= high:
            assert closest.tolist() == p.tolist()
        else:
            want = (p / distance if distance > 0 else np.array([1.0, 0.0])) \
                * min(max(distance, low), high)
            assert closest == pytest.approx(want, rel=1e-12, abs=1e-15)
        assert ARM.within_limits(q) == bool(np.all(q >= ARM.joint_min_rad)
                                            and np.all(q <= ARM.joint_max_rad))
