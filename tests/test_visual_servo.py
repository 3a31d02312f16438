"""Visual-servoing math: frame round trips, rotation compensation (aa §6.5), and the
relative-pose controller closing the loop on a double-integrator vehicle through a simulated
camera that looks at a fixed marker."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from missionlang.control.visual_servo import (
    ALVAR_MARKER_OFFSET,
    FORWARD_CAMERA,
    PoseYaw,
    RelativePoseConfig,
    RelativePoseController,
    VisualServoFrames,
    euler_zyx,
    goal_in_marker_frame,
    goal_in_vehicle_frame,
    invert_transform,
    make_transform,
    marker_in_vehicle_frame,
    rotation_zyx,
    wrap_rad,
)

Mat = npt.NDArray[np.float64]
DT_S = 0.02
G = np.array([0.0, 0.0, -9.81])


def _tilted_camera() -> tuple[float, float, float, float, float, float]:
    """A forward camera 10 cm ahead of and 5 cm below the body origin, pitched 20 deg down."""
    forward = rotation_zyx(*FORWARD_CAMERA[3:])
    roll, pitch, yaw = euler_zyx(rotation_zyx(0.0, math.radians(20.0), 0.0) @ forward)
    return (0.1, 0.0, -0.05, roll, pitch, yaw)


FRAMES = VisualServoFrames(camera_in_body=_tilted_camera(), marker_offset=ALVAR_MARKER_OFFSET)
# A marker on a wall: M has z up and yaw 0.4 rad in the world, so the wall normal (out of the
# wall, -y_M) points to yaw 0.4 - pi/2.
MARKER_WORLD = PoseYaw(3.0, 1.0, 1.5, 0.4)


def _in_front(x_m: float, y_m: float, z_m: float) -> npt.NDArray[np.float64]:
    """A world position given in the marker frame M (y < 0 is out in front of the wall)."""
    return MARKER_WORLD.compose(PoseYaw(x_m, y_m, z_m, 0.0)).position_m


def _camera_sees(marker_world: PoseYaw, position_m: npt.ArrayLike, roll: float, pitch: float,
                 yaw: float, frames: VisualServoFrames = FRAMES) -> Mat:
    """What a perfect tracker reports, T_C_K, for a vehicle at ``position_m`` with that
    attitude."""
    world_from_body = make_transform(rotation_zyx(roll, pitch, yaw), position_m)
    world_from_camera = world_from_body @ frames.body_from_camera()
    world_from_tracked = marker_world.to_transform() @ invert_transform(
        frames.tracked_from_marker())
    return invert_transform(world_from_camera) @ world_from_tracked


# ----------------------------------------------------------------------------- frames

def test_rotation_and_transform_round_trips() -> None:
    rng = np.random.default_rng(1)
    for roll, pitch, yaw in rng.uniform(-1.5, 1.5, size=(200, 3)):
        rotation = rotation_zyx(roll, pitch, yaw)
        assert rotation.T @ rotation == pytest.approx(np.eye(3), abs=1e-12)
        assert euler_zyx(rotation) == pytest.approx((roll, pitch, yaw), abs=1e-9)
        transform = make_transform(rotation, rng.normal(size=3))
        assert invert_transform(transform) @ transform == pytest.approx(np.eye(4), abs=1e-12)
        assert transform @ invert_transform(transform) == pytest.approx(np.eye(4), abs=1e-12)
    # gimbal lock still gives a rotation that rebuilds the matrix
    locked = rotation_zyx(0.3, math.pi / 2, 0.2)
    assert rotation_zyx(*euler_zyx(locked)) == pytest.approx(locked, abs=1e-9)


def test_pose_yaw_round_trips() -> None:
    rng = np.random.default_rng(2)
    for values in rng.uniform(-3.0, 3.0, size=(200, 8)):
        a = PoseYaw(*values[:4])
        b = PoseYaw(*values[4:])
        back = PoseYaw.from_transform(a.to_transform())
        assert back.position_m == pytest.approx(a.position_m)
        assert wrap_rad(back.yaw_rad - a.yaw_rad) == pytest.approx(0.0, abs=1e-12)
        # compose agrees with the matrix product, and the inverse undoes it
        via_matrix = PoseYaw.from_transform(a.to_transform() @ b.to_transform())
        composed = a.compose(b)
        assert composed.position_m == pytest.approx(via_matrix.position_m, abs=1e-12)
        assert wrap_rad(composed.yaw_rad - via_matrix.yaw_rad) == pytest.approx(0.0, abs=1e-12)
        identity = a.inverse().compose(a)
        assert identity.position_m == pytest.approx(np.zeros(3), abs=1e-12)
        assert identity.yaw_rad == pytest.approx(0.0, abs=1e-12)
        # goal in the marker frame -> V -> back to the marker frame
        target = goal_in_vehicle_frame(a, b)
        again = goal_in_marker_frame(target, a)
        assert again.position_m == pytest.approx(b.position_m, abs=1e-12)
        assert wrap_rad(again.yaw_rad - b.yaw_rad) == pytest.approx(0.0, abs=1e-12)


def test_forward_camera_and_alvar_offset_axes() -> None:
    camera = rotation_zyx(*FORWARD_CAMERA[3:])
    # optical axis (camera z) forward, image x to the right, image y down, in body axes
    assert camera[:, 2] == pytest.approx([1, 0, 0], abs=1e-15)
    assert camera[:, 0] == pytest.approx([0, -1, 0], abs=1e-15)
    assert camera[:, 1] == pytest.approx([0, 0, -1], abs=1e-15)
    offset = rotation_zyx(*ALVAR_MARKER_OFFSET[3:])
    # M in the tracker's marker frame K (z out of the face, y up the face): z_M = y_K (up),
    # y_M = -z_K (into the wall)
    assert offset[:, 2] == pytest.approx([0, 1, 0], abs=1e-15)
    assert offset[:, 1] == pytest.approx([0, 0, -1], abs=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_rotation_compensation(seed: int) -> None:
    """A marker seen from a tilted vehicle gives the same V-frame target as from a level one."""
    rng = np.random.default_rng(seed)
    # somewhere in front of the wall, roughly facing it (the vehicle's x along y_M)
    vehicle = _in_front(0.2, -2.0, -0.3) + rng.normal(0.0, 0.3, 3)
    yaw = MARKER_WORLD.yaw_rad + math.pi / 2 + rng.uniform(-0.5, 0.5)
    goal = PoseYaw(0.03, -0.68, 0.28, math.pi / 2)  # the deployed pick goal, aa §7.2
    level_marker = marker_in_vehicle_frame(_camera_sees(MARKER_WORLD, vehicle, 0.0, 0.0, yaw),
                                           0.0, 0.0, yaw, FRAMES)
    expected_marker = MARKER_WORLD.position_m - vehicle
    assert level_marker.position_m == pytest.approx(expected_marker, abs=1e-12)
    assert level_marker.yaw_rad == pytest.approx(MARKER_WORLD.yaw_rad, abs=1e-12)
    level = goal_in_vehicle_frame(level_marker, goal)
    uncompensated = []
    for roll, pitch in rng.uniform(-0.35, 0.35, size=(20, 2)):
        seen = _camera_sees(MARKER_WORLD, vehicle, roll, pitch, yaw)
        tilted = goal_in_vehicle_frame(marker_in_vehicle_frame(seen, roll, pitch, yaw, FRAMES),
                                       goal)
        assert tilted.position_m == pytest.approx(level.position_m, abs=1e-12)
        assert tilted.yaw_rad == pytest.approx(level.yaw_rad, abs=1e-12)
        # without compensation (pretending to be level) the target would move
        wrong = marker_in_vehicle_frame(seen, 0.0, 0.0, yaw, FRAMES)
        uncompensated.append(float(np.linalg.norm(wrong.position_m - level_marker.position_m)))
    assert max(uncompensated) > 0.2
    # and the target is the marker-frame goal in the world, relative to the vehicle
    world_goal = MARKER_WORLD.compose(goal)
    assert level.position_m == pytest.approx(world_goal.position_m - vehicle, abs=1e-12)
    # the goal puts the vehicle 0.68 m out from the wall, facing the marker
    assert wrap_rad(world_goal.yaw_rad - MARKER_WORLD.yaw_rad - math.pi / 2) == pytest.approx(
        0.0, abs=1e-12)


# ----------------------------------------------------------------------------- controller

def _fly(controller: RelativePoseController, goal: PoseYaw, start: npt.ArrayLike,
         yaw0: float, duration_s: float, disturbance_m_s2: npt.ArrayLike = (0.0, 0.0, 0.0)
         ) -> tuple[npt.NDArray[np.float64], float, list[bool]]:
    """Close the loop: camera -> V-frame target -> a_d -> a double integrator. Roll and pitch
    follow the thrust direction a_d - g, so the camera really tilts."""
    position = np.array(start, dtype=np.float64)
    velocity = np.zeros(3)
    yaw = yaw0
    roll = pitch = 0.0
    converged = []
    controller.reset()
    for k in range(round(duration_s / DT_S)):
        seen = _camera_sees(MARKER_WORLD, position, roll, pitch, yaw)
        target = goal_in_vehicle_frame(marker_in_vehicle_frame(seen, roll, pitch, yaw, FRAMES),
                                       goal)
        cmd = controller.update(k * DT_S, target, velocity, yaw)
        thrust_dir = rotation_zyx(0.0, 0.0, -yaw) @ (cmd.acceleration_m_s2 - G)
        roll = math.asin(-thrust_dir[1] / np.linalg.norm(thrust_dir))
        pitch = math.atan2(thrust_dir[0], thrust_dir[2])
        velocity = velocity + DT_S * (cmd.acceleration_m_s2 + np.asarray(disturbance_m_s2))
        position = position + DT_S * velocity
        yaw = wrap_rad(yaw + DT_S * cmd.yaw_rate_rad_s)
        converged.append(cmd.converged)
    return position, yaw, converged


def test_tracking_drives_a_double_integrator_to_the_goal() -> None:
    goal = PoseYaw(0.0, -0.7, 0.2, math.pi / 2)
    world_goal = MARKER_WORLD.compose(goal)
    position, yaw, converged = _fly(RelativePoseController(), goal, _in_front(0.5, -2.5, -0.5),
                                    1.5, 40.0)
    assert position == pytest.approx(world_goal.position_m, abs=1e-3)
    assert wrap_rad(yaw - world_goal.yaw_rad) == pytest.approx(0.0, abs=1e-3)
    assert converged[-1] and not converged[0]


def test_velocity_integrator_rejects_a_horizontal_disturbance() -> None:
    goal = PoseYaw(0.0, -0.7, 0.2, math.pi / 2)
    world_goal = MARKER_WORLD.compose(goal)
    wind = (0.15, -0.1, 0.0)
    position, _, _ = _fly(RelativePoseController(), goal, _in_front(-0.6, -1.8, 0.4), 2.2, 60.0,
                          wind)
    assert position == pytest.approx(world_goal.position_m, abs=2e-3)
    no_integrator = RelativePoseController(RelativePoseConfig(velocity_i_gain_xy_per_s2=0.0))
    position, _, _ = _fly(no_integrator, goal, _in_front(-0.6, -1.8, 0.4), 2.2, 60.0,
                          wind)
    assert np.linalg.norm(position[:2] - world_goal.position_m[:2]) > 0.02


def test_controller_laws_and_limits() -> None:
    controller = RelativePoseController()
    small = controller.update(0.0, PoseYaw(0.1, -0.05, 0.02, 0.3), np.zeros(3), 0.1)
    # test-verified in the original (aa §6.5): v = position_gain * error, yaw rate =
    # yaw_gain * wrap(yaw_D - yaw) while unsaturated
    assert small.velocity_ref_m_s == pytest.approx([0.1, -0.05, 0.02])
    assert small.yaw_rate_rad_s == pytest.approx(0.6 * 0.2)
    assert small.acceleration_m_s2 == pytest.approx([0.4, -0.2, 0.1])
    big = controller.update(0.02, PoseYaw(5.0, -3.0, 2.0, 2.0), np.zeros(3), -1.0)
    assert big.velocity_ref_m_s == pytest.approx([0.3, -0.3, 0.3])  # per component, 0.3 m/s
    assert np.linalg.norm(big.acceleration_m_s2) == pytest.approx(0.8)  # max_acc_norm
    assert big.yaw_rate_rad_s == pytest.approx(0.3)  # max_yaw_rate
    across = controller.update(0.04, PoseYaw(0.0, 0.0, 0.0, 3.0), np.zeros(3), -3.0)
    assert across.yaw_error_rad == pytest.approx(6.0 - 2 * math.pi)  # the short way round
    assert across.yaw_rate_rad_s < 0.0
    lost = controller.update(0.06, None, [0.2, 0.0, -0.1], 0.0)
    assert not lost.tracking and not lost.converged
    brake = np.array([-0.8, 0.0, 0.5])  # -kv * v, then limited to the 0.8 m/s^2 norm
    assert lost.acceleration_m_s2 == pytest.approx(brake * 0.8 / np.linalg.norm(brake))
    # no integration on the first tick after a reset
    controller.reset()
    assert np.all(controller.update(3.0, PoseYaw(1, 0, 0, 0), np.zeros(3), 0.0).integral_m == 0)


def test_convergence_needs_position_yaw_and_rest() -> None:
    controller = RelativePoseController()
    assert controller.update(0.0, PoseYaw(0.05, 0.0, 0.0, 0.05), np.zeros(3), 0.0).converged
    assert not controller.update(0.0, PoseYaw(0.2, 0.0, 0.0, 0.0), np.zeros(3), 0.0).converged
    assert not controller.update(0.0, PoseYaw(0.0, 0.0, 0.0, 0.2), np.zeros(3), 0.0).converged
    assert not controller.update(0.0, PoseYaw(0.0, 0.0, 0.0, 0.0), [0.2, 0, 0], 0.0).converged


@pytest.mark.parametrize("make, message", [
    (lambda: PoseYaw(0.0, float("nan"), 0.0, 0.0), "PoseYaw.y_m must be finite"),
    (lambda: VisualServoFrames(camera_in_body=(0.0,) * 5), "6 finite numbers"),  # type: ignore
    (lambda: RelativePoseConfig(max_velocity_m_s=0.0), "max_velocity_m_s must be > 0"),
    (lambda: RelativePoseConfig(position_gain_per_s=-1.0), "position_gain_per_s must be"),
    (lambda: invert_transform(np.eye(3)), "shape \\(4, 4\\)"),
    (lambda: marker_in_vehicle_frame(np.eye(4), float("inf"), 0.0, 0.0), "roll_rad must be"),
    (lambda: RelativePoseController().update(0.0, None, [0.0, float("nan"), 0.0], 0.0),
     "velocity_m_s must be finite"),
])
def test_invalid_inputs_raise(make: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()  # type: ignore[operator]


def test_time_must_not_go_backwards() -> None:
    controller = RelativePoseController()
    controller.update(1.0, None, np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="time went backwards"):
        controller.update(0.5, None, np.zeros(3), 0.0)
