"""Sensor health (S25): NaN, infinite, out-of-range and frozen values mark their sensor
unhealthy, its signals hold their last good values, and each change is reported."""

from __future__ import annotations

import math

from missionlang.estimation.health import FROZEN_S, GROUPS, HEALTH_SIGNALS, HealthMonitor

GOOD = {"pose.roll": 0.01, "pose.pitch": -0.02, "pose.yaw": 0.3, "pose.x": 1.0, "pose.y": 0.0,
        "pose.z": 1.5, "velocity.x": 0.2, "velocity.y": 0.0, "velocity.z": 0.0, "speed": 0.2,
        "battery.percent": 80.0, "battery.voltage": 24.0,
        "camera.detections": ({"id": 11, "x": 1.0, "age": 0.05},)}


def test_healthy_values_pass_through() -> None:
    m = HealthMonitor()
    out = m.update(0.0, GOOD)
    assert {k: v for k, v in out.items() if not k.endswith(".healthy")} == {}
    assert all(out[name] is True for name in HEALTH_SIGNALS) and m.changes == []
    assert set(HEALTH_SIGNALS) == {f"{g}.healthy" for g in GROUPS}


def test_a_nan_holds_the_group_and_recovers() -> None:
    m = HealthMonitor()
    m.update(0.0, GOOD)
    out = m.update(0.02, {**GOOD, "pose.pitch": math.nan, "pose.roll": 0.5})
    assert out["imu.healthy"] is False and out["position.healthy"] is True
    assert out["pose.pitch"] == -0.02 and out["pose.roll"] == 0.01  # the whole group held
    assert [(c.sensor, c.healthy) for c in m.changes] == [("imu", False)]
    assert "pose.pitch is nan" in m.changes[0].reason and m.reason("imu")
    out = m.update(0.04, {**GOOD, "pose.pitch": 0.1})
    assert out["imu.healthy"] is True and "pose.pitch" not in out
    assert [(c.sensor, c.healthy, c.reason) for c in m.changes] == [("imu", True, "recovered")]


def test_out_of_range_and_bad_records() -> None:
    m = HealthMonitor()
    out = m.update(0.0, {**GOOD, "battery.percent": 140.0})
    assert out["battery.healthy"] is False and "outside [0, 100]" in m.reason("battery")
    out = m.update(0.02, {**GOOD, "camera.detections": ({"id": 11, "x": math.inf},)})
    assert out["camera.healthy"] is False and "'x' is inf" in m.reason("camera")
    out = m.update(0.04, {**GOOD, "pose.z": "high"})
    assert out["position.healthy"] is False


def test_a_stale_camera_frame_is_unhealthy() -> None:
    m = HealthMonitor()
    out = m.update(0.0, {**GOOD, "camera.detections": ({"id": 11, "x": 1.0, "age": 1.5},)})
    assert out["camera.healthy"] is False and "1.5 s old" in m.reason("camera")
    assert m.update(0.1, {**GOOD, "camera.detections": ()})["camera.healthy"] is True


def test_a_frozen_position_while_moving_is_unhealthy_and_at_rest_is_not() -> None:
    m = HealthMonitor()
    t = 0.0
    while t < FROZEN_S + 0.1:
        out = m.update(t, GOOD)  # bit for bit the same, at a reported 0.2 m/s
        t += 0.02
    assert out["position.healthy"] is False and "frozen" in m.reason("position")
    still = {**GOOD, "velocity.x": 0.0, "speed": 0.0}
    m = HealthMonitor()
    for k in range(100):
        out = m.update(k * 0.02, still)
    assert out["position.healthy"] is True
