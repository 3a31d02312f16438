"""The depth sensor's point cloud and the least-squares plane fit (paper section VII-A)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missionlang.sim.camera import Rectangle, look_at
from missionlang.sim.depth import DepthSensor, DepthSensorConfig, fit_plane


def wall_pose(position_m: list[float], yaw_rad: float = 0.0) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    z = np.array([-s, -c, 0.0])
    y = np.array([0.0, 0.0, 1.0])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    pose[:3, 3] = position_m
    return pose


ROI = Rectangle(wall_pose([0.1, 0.0, 1.2], 0.3), 0.4, 0.3)
CAMERA = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.1])


def test_cloud_lies_on_the_region_in_the_camera_frame() -> None:
    exact = DepthSensor(DepthSensorConfig(depth_noise_m=0.0, depth_noise_per_m2=0.0))
    points = exact.measure(0.0, ROI, CAMERA)
    assert points.shape[1] == 3 and len(points) > 100
    world = points @ CAMERA[:3, :3].T + CAMERA[:3, 3]
    local = (world - ROI.pose[:3, 3]) @ ROI.pose[:3, :3]
    np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-12)
    assert np.all(np.abs(local[:, 0]) <= 0.2) and np.all(np.abs(local[:, 1]) <= 0.15)
    assert np.ptp(local[:, 0]) > 0.35 and np.ptp(local[:, 1]) > 0.25  # covers the region
    assert np.all(points[:, 2] > 0.0)


def test_plane_fit_recovers_the_plane_within_the_noise() -> None:
    config = DepthSensorConfig(depth_noise_m=0.003, depth_noise_per_m2=0.0)
    points = DepthSensor(config, seed=4).measure(0.0, ROI, CAMERA)
    normal, offset, rms = fit_plane(points)
    t_c_r = np.linalg.inv(CAMERA) @ ROI.pose
    true_normal = t_c_r[:3, 2]  # the face normal points at the camera
    true_offset = float(true_normal @ t_c_r[:3, 3])
    assert true_offset < 0.0 and offset < 0.0
    n = len(points)
    assert math.degrees(math.acos(min(1.0, float(normal @ true_normal)))) < 1.0
    assert abs(offset - true_offset) < 5 * 0.003 / math.sqrt(n) + 1e-3
    # noise along the rays is almost along the normal here: the residual is about sigma
    assert 0.6 * 0.003 < rms < 1.2 * 0.003


def test_fit_plane_exact_and_orientation() -> None:
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1.0, 1.0, (50, 2))
    points = np.column_stack([xy, np.full(50, 2.0)])  # the plane z = 2
    normal, offset, rms = fit_plane(points)
    np.testing.assert_allclose(normal, [0.0, 0.0, -1.0], atol=1e-12)
    assert offset == pytest.approx(-2.0) and rms == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="collinear"):
        fit_plane([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]])
    with pytest.raises(ValueError, match="N >= 3"):
        fit_plane([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])


def test_out_of_view_behind_or_out_of_range_gives_nothing() -> None:
    sensor = DepthSensor()
    away = look_at([0.0, -1.0, 1.0], [0.0, -2.0, 1.0])
    assert sensor.measure(0.0, ROI, away).shape == (0, 3)
    aside = look_at([0.0, -1.0, 1.0], [-5.0, -1.0, 1.0])
    assert sensor.measure(0.0, ROI, aside).shape == (0, 3)
    from_behind = look_at([0.0, 1.0, 1.0], [0.0, 0.0, 1.1])
    assert sensor.measure(0.0, ROI, from_behind).shape == (0, 3)
    short = DepthSensor(DepthSensorConfig(max_range_m=0.5))
    assert short.measure(0.0, ROI, CAMERA).shape == (0, 3)


def test_partly_in_view_gives_part_of_the_region() -> None:
    sensor = DepthSensor(DepthSensorConfig(depth_noise_m=0.0, depth_noise_per_m2=0.0))
    full = sensor.measure(0.0, ROI, CAMERA)
    edge = look_at([0.0, -1.0, 1.0], [1.05, 0.0, 1.1])  # the region at the image's left edge
    part = sensor.measure(0.0, ROI, edge)
    assert len(part) > 0 and len(full) > 0

    def width_m(points: np.ndarray, camera_pose: np.ndarray) -> float:
        world = points @ camera_pose[:3, :3].T + camera_pose[:3, 3]
        return float(np.ptp(((world - ROI.pose[:3, 3]) @ ROI.pose[:3, :3])[:, 0]))

    assert width_m(full, CAMERA) > 0.35 and width_m(part, edge) < 0.3


def test_deterministic_per_seed_and_time() -> None:
    a = DepthSensor(seed=7).measure(0.25, ROI, CAMERA)
    b = DepthSensor(seed=7).measure(0.25, ROI, CAMERA)
    c = DepthSensor(seed=8).measure(0.25, ROI, CAMERA)
    d = DepthSensor(seed=7).measure(0.5, ROI, CAMERA)
    assert np.array_equal(a, b)
    assert a.shape == c.shape and not np.array_equal(a, c)
    assert not np.array_equal(a, d)


def test_noise_grows_with_depth() -> None:
    config = DepthSensorConfig(depth_noise_m=0.0, depth_noise_per_m2=0.002)
    near_roi = Rectangle(wall_pose([0.0, 0.0, 1.0]), 0.3, 0.3)
    for distance_m in (1.0, 3.0):
        camera_pose = look_at([0.0, -distance_m, 1.0], [0.0, 0.0, 1.0])
        _, _, rms = fit_plane(DepthSensor(config, seed=1).measure(0.0, near_roi, camera_pose))
        assert rms == pytest.approx(0.002 * distance_m ** 2, rel=0.3)
