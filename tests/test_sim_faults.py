"""Faults in the sim adapter: every kind injected once, with its visible effect on the signals;
the world file's random drop-outs; wind; checks of bad faults (issue 5 item 6)."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest

from missionlang.adapters.base import AdapterError
from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.sim import SimAdapter
from missionlang.faults import FAULT_KINDS, Fault
from missionlang.sim.vehicle import VehicleConfig

CALM = Path(__file__).parent / "worlds" / "airborne_calm.yaml"
RATE_HZ = 50.0


def _fly(a: SimAdapter, until_s: float, plan: dict[float, dict[str, Any]] | None = None,
         ) -> list[dict[str, Any]]:
    """Observe at the mission rate up to ``until_s``, sending ``plan[t]`` at ``t``; hold the
    start pose with the adapter's own position loop."""
    plan = plan or {}
    start = a.vehicle.position_m
    out = []
    n = round(until_s * RATE_HZ)
    for k in range(n + 1):
        t = k / RATE_HZ
        obs = dict(a.observe(t))
        obs["t"] = t
        out.append(obs)
        commands = {"position_setpoint": list(start)} if k == 0 else {}
        commands.update(plan.get(round(t, 6), {}))
        if commands:
            a.command(t, commands)
    return out


def _at(obs: list[dict[str, Any]], t: float) -> dict[str, Any]:
    return obs[round(t * RATE_HZ)]


def _inject(a: SimAdapter, kind: str, at_s: float, until_s: float | None = None,
            **args: Any) -> None:
    a.schedule_faults([Fault(kind, at_s, until_s, args)])


def test_marker_lost_removes_one_marker_then_gives_it_back() -> None:
    a = SimAdapter(seed=1, world=CALM)
    _inject(a, "marker_lost", 1.0, 2.0, marker=11)
    obs = _fly(a, 3.0)
    ids = [{d["id"] for d in o["camera.detections"]} for o in obs]
    assert 11 in ids[round(0.9 * RATE_HZ)]
    assert all(11 not in s and 12 in s for s in ids[round(1.1 * RATE_HZ):round(2 * RATE_HZ)])
    assert 11 in ids[round(2.2 * RATE_HZ)]
    assert _at(obs, 1.5)["camera.markers_visible"] == _at(obs, 0.5)["camera.markers_visible"] - 1


def test_marker_lost_without_an_id_blinds_the_camera() -> None:
    a = SimAdapter(seed=1, world=CALM)
    _inject(a, "marker_lost", 0.5, 1.0)
    obs = _fly(a, 1.5)
    assert _at(obs, 0.7)["camera.markers_visible"] == 0
    assert _at(obs, 1.3)["camera.markers_visible"] > 0


def test_frame_drop_holds_the_last_frame_which_grows_old() -> None:
    a = SimAdapter(seed=1, world=CALM)
    _inject(a, "frame_drop", 1.0, 2.0)
    obs = _fly(a, 2.5)
    ages = [max((d["age"] for d in o["camera.detections"]), default=0.0) for o in obs]
    assert max(ages[:round(1.0 * RATE_HZ)]) < 0.1 + 1e-9  # a 10 fps camera, held between
    assert ages[round(1.9 * RATE_HZ)] == pytest.approx(1.0, abs=0.11)
    assert ages[round(2.3 * RATE_HZ)] < 0.1 + 1e-9


def _over_package(seed: int, world: Path = CALM) -> tuple[SimAdapter, float, float]:
    w = SimAdapter(seed=seed, world=world).world_model
    assert w.table is not None
    package = w.packages[1]
    config = VehicleConfig(mass_kg=w.vehicle.mass_kg, moment_kg_m2=w.vehicle.inertia_kg_m2,
                           start_position_m=(package.x_m, 1.6))
    a = SimAdapter(seed=seed, world=world, vehicle_config=config)
    reach = (-w.vehicle.arm.mount_z_m + sum(w.vehicle.arm.link_lengths_m)
             + a.gripper.config.pad_radius_m)
    return a, package.x_m, w.table.height_m + package.height_m + reach - 0.01


def test_depth_lost_empties_the_point_cloud_and_keeps_its_noise_in_step() -> None:
    wall = Path(__file__).resolve().parent.parent / "tests" / "worlds" / "wall_airborne.yaml"
    a = SimAdapter(seed=1, world=wall)
    _inject(a, "depth_lost", 1.0, 2.0)
    obs = _fly(a, 3.0)
    same = _fly(SimAdapter(seed=1, world=wall), 3.0)
    assert len(_at(obs, 0.8)["depth.points"]) > 30
    assert _at(obs, 1.5)["depth.points"] == ()
    assert _at(obs, 2.6)["depth.points"] == _at(same, 2.6)["depth.points"]  # back, unchanged


@pytest.mark.parametrize("faulty", [False, True])
def test_grasp_fails_spoils_the_next_attach_only(faulty: bool) -> None:
    a, x, press_z = _over_package(3)
    if faulty:
        _inject(a, "grasp_fails", 0.5)
    obs = _fly(a, 12.0, {4.0: {"position_setpoint": [x, 0.0, press_z]},
                         8.0: {"position_setpoint": [x, 0.0, 1.6]}})
    assert any(o["gripper.engaged"] for o in obs)  # the pad landed on the plate either way
    assert a.gripper.attach_attempts == 1
    assert a.gripper.attached is (not faulty)
    assert obs[-1]["gripper.engaged"] is (not faulty)  # lifted with it, or without it
    assert a.gripper.config.attach_failure_probability == 0.0  # the world's, back again


def test_grip_lost_drops_the_held_package_without_a_push() -> None:
    a, x, press_z = _over_package(3)
    _inject(a, "grip_lost", 10.0)
    obs = _fly(a, 13.0, {4.0: {"position_setpoint": [x, 0.0, press_z]},
                         8.0: {"position_setpoint": [x, 0.0, 1.6]}})
    held = a.gripper.attached_body
    assert held is None  # let go at 10 s...
    before = _at(obs, 9.9)
    assert before["gripper.engaged"] is True and _at(obs, 10.1)["gripper.engaged"] is False
    assert a.gripper.attach_attempts == 1  # ...and not grabbed again on the way down
    package = min(a.world_model.packages, key=lambda p: abs(p.x_m - x))
    body = next(b for b in a.space.bodies if abs(b.position.x - package.x_m) < 0.05
                and b.mass == pytest.approx(package.mass_kg))
    assert abs(body.position.x - package.x_m) < 0.05  # it fell straight, no sideways push
    assert body.position.y < before["pose.z"] - 0.3  # well below the vehicle: it fell


def test_arm_power_off_lets_the_arm_sag_and_comes_back() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "arm_power_off", 1.0, 3.0)
    obs = _fly(a, 3.5, {0.02: {"arm_cartesian": [0.45, 0.2]}})
    assert _at(obs, 0.9)["arm.powered"] is True
    assert _at(obs, 1.5)["arm.powered"] is False
    assert _at(obs, 3.2)["arm.powered"] is True
    # Without power the raised arm falls back towards hanging (joint 1 near 0).
    assert abs(_at(obs, 2.8)["arm.joint1"]) < abs(_at(obs, 0.98)["arm.joint1"]) - 0.2


def test_pilot_takeover_ignores_commands_and_hands_back() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "pilot_takeover", 1.0, 3.0)
    x0, _, z0 = a.vehicle.position_m
    obs = _fly(a, 6.0, {1.2: {"position_setpoint": [x0 + 0.5, 0.0, z0]}})
    assert _at(obs, 0.9)["autopilot.sdk_mode"] is True
    assert _at(obs, 2.0)["autopilot.sdk_mode"] is False
    assert abs(_at(obs, 2.9)["pose.x"] - x0) < 0.05  # the pilot holds it where it was
    assert _at(obs, 3.1)["autopilot.sdk_mode"] is True
    assert _at(obs, 6.0)["pose.x"] > x0 + 0.25  # the setpoint acts once handed back


def test_battery_drop_lowers_charge_voltage_and_thrust_gain() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "battery_drop", 1.0, percent=20.0)
    obs = _fly(a, 6.0)
    before, after = _at(obs, 0.98), _at(obs, 1.1)
    assert before["battery.percent"] > 99.0 and after["battery.percent"] <= 20.0
    assert after["battery.voltage"] < before["battery.voltage"] - 1.0
    # The true thrust gain falls with the voltage, and the estimator follows it down.
    assert _at(obs, 6.0)["estimator.thrust_gain"] < before["estimator.thrust_gain"] - 0.005


def test_external_force_shows_in_the_contact_force_estimate() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "external_force", 2.0, 5.0, x=6.0)
    obs = _fly(a, 7.0)
    assert abs(_at(obs, 1.9)["estimator.contact_force.x"]) < 1.0
    assert _at(obs, 4.5)["estimator.contact_force.x"] == pytest.approx(6.0, abs=1.2)
    assert abs(_at(obs, 7.0)["estimator.contact_force.x"]) < 1.0


def test_imu_nan_blanks_the_attitude_and_the_estimators_hold() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "imu_nan", 1.0, 1.5)
    obs = _fly(a, 3.0)
    during = _at(obs, 1.2)
    assert all(math.isnan(during[k]) for k in ("pose.roll", "pose.pitch", "pose.yaw"))
    # The fault starts with the physics step at 1 s, after the observation at 1 s.
    assert during["estimator.thrust_gain"] == _at(obs, 1.0)["estimator.thrust_gain"]
    after = _at(obs, 1.6)
    assert all(math.isfinite(after[k]) for k in ("pose.roll", "pose.pitch", "pose.yaw"))
    assert abs(obs[-1]["pose.z"] - 1.5) < 0.05  # the hold loop rode it out


def test_wind_gust_pushes_the_vehicle_downwind() -> None:
    a = SimAdapter(seed=2, world=CALM)
    _inject(a, "wind_gust", 1.0, 4.0, x=4.0)
    obs = _fly(a, 4.0)
    x0 = _at(obs, 1.0)["pose.x"]
    assert _at(obs, 3.0)["pose.x"] > x0 + 0.05
    # Drag of ~1.7 N shows in the contact-force estimate as a push along +x.
    assert _at(obs, 3.9)["estimator.contact_force.x"] > 0.8


def test_every_fault_kind_is_tested_here() -> None:
    source = Path(__file__).read_text(encoding="utf-8")
    tested = set(re.findall(r'_inject\(a, "([a-z_]+)"', source))
    assert tested == set(FAULT_KINDS), f"untested: {sorted(set(FAULT_KINDS) - tested)}"


def test_faults_are_deterministic() -> None:
    def run() -> list[dict[str, Any]]:
        a = SimAdapter(seed=9)
        a.schedule_faults([Fault("wind_gust", 0.5, 1.5, {"x": 2.0}),
                           Fault("external_force", 1.0, 1.2, {"z": 3.0}),
                           Fault("marker_lost", 0.3, 0.8, {})])
        return _fly(a, 2.0)
    assert run() == run()


def test_bad_faults_are_refused_with_the_reason() -> None:
    a = SimAdapter(world=CALM)
    with pytest.raises(AdapterError, match="needs 'until'"):
        a.schedule_faults([Fault("external_force", 1.0, None, {"x": 1.0})])
    with pytest.raises(AdapterError, match="unknown fault 'gremlins'"):
        a.schedule_faults([Fault("gremlins", 1.0, 2.0)])
    a.observe(2.0)
    with pytest.raises(AdapterError, match="in the past"):
        a.schedule_faults([Fault("imu_nan", 1.0, 3.0)])
    with pytest.raises(AdapterError, match="cannot inject the fault 'imu_nan'") as info:
        KinematicAdapter().schedule_faults([Fault("imu_nan", 1.0, 3.0)])
    assert info.value.hint is not None and "sim adapter supports all" in info.value.hint


def test_world_marker_loss_and_frame_drops_are_drawn_from_the_seed(tmp_path: Path) -> None:
    world = tmp_path / "lossy.yaml"
    world.write_text(CALM.read_text(encoding="utf-8")
                     + "faults: {marker_loss_probability: 0.3, frame_drop_probability: 0.2}\n",
                     encoding="utf-8")

    def run(seed: int) -> list[int]:
        return [o["camera.markers_visible"] for o in _fly(SimAdapter(seed=seed, world=world),
                                                          10.0)]
    calm = [o["camera.markers_visible"] for o in _fly(SimAdapter(seed=4, world=CALM), 10.0)]
    lossy = run(4)
    assert lossy == run(4) and lossy != run(5)
    assert min(lossy) < min(calm)  # some markers go missing for a while
    ages = [max((d["age"] for d in o["camera.detections"]), default=0.0)
            for o in _fly(SimAdapter(seed=4, world=world), 10.0)]
    assert max(ages) >= 0.2 - 1e-9  # a dropped frame leaves the last one, older
    # counted for a campaign's report: 10 s at 10 frames a second, about 20 % dropped
    counted = SimAdapter(seed=4, world=world)
    _fly(counted, 10.0)
    faults = counted.chance_faults()
    assert 8 <= faults["frames_dropped"] <= 35 and faults["marker_dropouts"] >= 1
    assert SimAdapter(seed=4, world=CALM).chance_faults()["frames_dropped"] == 0


def test_steady_wind_blows_a_free_vehicle_away(tmp_path: Path) -> None:
    world = tmp_path / "windy.yaml"
    world.write_text(CALM.read_text(encoding="utf-8").replace(
        "wind: {x: 0 m/s, z: 0 m/s, gust_std: 0 m/s}", "wind: {x: 2 m/s, z: 0 m/s}"),
        encoding="utf-8")
    # The hold loop has no integral action, so a steady push leaves a steady offset:
    # about F / (m Kp) = 0.72 N / (3.28 kg x 0.8 / s^2) = 0.27 m downwind.
    still = _fly(SimAdapter(world=CALM), 8.0)[-1]
    windy = _fly(SimAdapter(world=world), 8.0)[-1]
    assert abs(still["pose.x"]) < 0.01 and windy["pose.x"] > 0.15
    assert windy["estimator.contact_force.x"] > 0.4
