"""The ``sim`` adapter: pymunk world, the vehicle and its position loop, the estimators on the
IMU, the camera, determinism, and the same preflight mission as on ``kinematic``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from missionlang.adapters import DEFAULT_ADAPTER, adapters
from missionlang.adapters.base import INTERPRETER_SIGNALS, AdapterError, CommandRejected
from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.sim import (
    ARM_FOLDED_RAD,
    ARM_FORWARD_RAD,
    ARM_START_RAD,
    COMMANDS,
    LANDED_HEIGHT_M,
    SimAdapter,
)
from missionlang.cli.app import app
from missionlang.compiler import compile_file
from missionlang.faults import Fault
from missionlang.runner import run_mission
from missionlang.signals import STANDARD_SIGNALS
from missionlang.sim.depth import fit_plane
from missionlang.sim.vehicle import VehicleConfig

REPO = Path(__file__).resolve().parents[1]
CALM = Path(__file__).parent / "worlds" / "airborne_calm.yaml"  # in the air, still, no faults
RATE_HZ = 50.0


def _fly(adapter: SimAdapter, seconds: float, commands: dict[float, dict[str, Any]] | None = None,
         ) -> list[dict[str, Any]]:
    """Tick the adapter at the mission rate as the runner does: observe, then command."""
    commands = commands or {}
    out = []
    for k in range(round(seconds * RATE_HZ) + 1):
        t = k / RATE_HZ
        out.append(dict(adapter.observe(t)))
        adapter.command(t, commands.get(t, {}))
    return out


# ---------------------------------------------------------------------- interface
def test_registered_as_an_entry_point_and_the_default() -> None:
    reg = adapters()
    assert "sim" in reg.names()
    assert reg.get("sim") is SimAdapter
    assert DEFAULT_ADAPTER == "sim"


def test_signals_and_capabilities() -> None:
    a = SimAdapter(world=CALM)
    expected = {n for n in STANDARD_SIGNALS if n not in INTERPRETER_SIGNALS}
    assert set(a.signals()) == expected
    assert a.capabilities() == COMMANDS == {
        "rpyt", "position_setpoint", "yaw_setpoint", "arm_joint_velocity", "arm_cartesian",
        "arm_power", "gripper", "motors", "estimator"}
    obs = a.observe(0.0)
    assert set(obs) == expected
    # The arm starts powered and folded; the gripper touches nothing.
    assert obs["arm.powered"] is True and obs["gripper.engaged"] is False
    assert (obs["arm.joint1"], obs["arm.joint2"]) == pytest.approx(ARM_START_RAD, abs=1e-6)
    assert obs["autopilot.sdk_mode"] is True and obs["autopilot.armed"] is True
    assert obs["pose.x"] == 0.0 and obs["pose.z"] == 1.5  # table_shelf's start pose


def test_world_is_built_from_the_world_file() -> None:
    a = SimAdapter(seed=4)  # the default world
    w = a.world_model
    assert w.name == "table_shelf" and len(a.package_bodies) == len(w.packages) == 3
    assert w.table is not None
    _fly(a, 2.0)
    for package, body in zip(w.packages, a.package_bodies, strict=True):
        assert body.mass == pytest.approx(package.mass_kg)
        # Resting on the table top, where the world put it.
        assert body.position.y == pytest.approx(w.table.height_m + package.height_m / 2,
                                                abs=2e-3)
        assert body.position.x == pytest.approx(package.x_m, abs=1e-3)
    assert a.vehicle.config.mass_kg == w.vehicle.mass_kg


def test_missing_world_file_is_an_adapter_error(tmp_path: Path) -> None:
    with pytest.raises(AdapterError, match="no such world file"):
        SimAdapter(world=tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("world: 1\nname: x\n", encoding="utf-8")
    with pytest.raises(AdapterError):
        SimAdapter(world=bad)


def test_bad_commands_are_rejected_and_the_rest_applied() -> None:
    a = SimAdapter(world=CALM)
    a.observe(0.0)
    with pytest.raises(CommandRejected) as info:
        a.command(0.0, {"position_setpoint": [1, 2], "yaw_setpoint": 0.1,
                        "rpyt": {"roll_rad": 0.0}, "gripper": "engage"})
    assert len(info.value.problems) == 3
    assert a._yaw_target_rad == 0.1
    with pytest.raises(AdapterError, match="earlier"):
        a.observe(1.0)
        a.observe(0.5)


def test_camera_sees_markers_from_the_start_pose() -> None:
    a = SimAdapter(world=CALM)
    obs = a.observe(0.0)
    seen = [d.marker_id for d in a.detections(0.0)]
    assert obs["camera.markers_visible"] == len(seen) > 0
    world_ids = {p.marker_id for p in a.world_model.packages}
    assert a.world_model.shelf is not None
    world_ids |= {s.marker_id for s in a.world_model.shelf.slots}
    assert set(seen) <= world_ids


# ---------------------------------------------------------------------- flight
def test_hovers_at_the_start_pose_when_commanded_its_own_position() -> None:
    a = SimAdapter(seed=1, world=CALM)
    start = a.vehicle.position_m
    obs = _fly(a, 10.0, {0.0: {"position_setpoint": list(start), "yaw_setpoint": 0.0}})
    # The thrust-gain estimate starts at 0.16 against a true ~0.17, so the vehicle first
    # climbs (about 6 cm at 1.5 s) until the estimate has converged, then settles back.
    for k, o in enumerate(obs):
        bound = 0.08 if k < 5 * RATE_HZ else 0.01
        assert math.hypot(o["pose.x"] - start[0], o["pose.z"] - start[2]) < bound
    last = obs[-50:]  # the last second
    assert max(o["tracking.error"] for o in last) < 0.02
    assert max(o["speed"] for o in last) < 0.05


def test_position_setpoint_step_is_reached_in_a_few_seconds() -> None:
    a = SimAdapter(seed=2, world=CALM)
    target = (0.5, 0.0, 2.0)
    obs = _fly(a, 8.0, {1.0: {"position_setpoint": list(target)}})
    after = [o for k, o in enumerate(obs) if k / RATE_HZ >= 5.0]  # 4 s after the step
    for o in after:
        assert math.hypot(o["pose.x"] - target[0], o["pose.z"] - target[2]) < 0.05
        assert o["tracking.error"] < 0.05
    assert after[-1]["speed"] < 0.1


def test_rpyt_goes_to_the_autopilot() -> None:
    a = SimAdapter(world=CALM)
    a.observe(0.0)
    hover = 9.81 / a.vehicle.thrust_gain_m_s2
    rpyt = {"roll_rad": 0.0, "pitch_rad": 0.1, "yaw_rate_rad_s": 0.0,
            "thrust_normalised": hover}
    obs = _fly(a, 1.0, {0.0: {"rpyt": rpyt}})
    assert a.vehicle.applied_command == (0.0, 0.1, 0.0, hover)
    assert obs[-1]["velocity.x"] > 0.2  # pitched forward: accelerates toward +x
    assert obs[-1]["tracking.error"] == 0.0  # no position setpoint in rpyt mode


def test_same_seed_gives_identical_observations() -> None:
    plan: dict[float, dict[str, Any]] = {0.5: {"position_setpoint": [0.3, 0.0, 1.8]},
                                         2.0: {"yaw_setpoint": 0.2}}
    first = _fly(SimAdapter(seed=7, world=CALM), 4.0, plan)
    second = _fly(SimAdapter(seed=7, world=CALM), 4.0, plan)
    assert first == second  # bit-identical, NaN-free
    other = _fly(SimAdapter(seed=8, world=CALM), 4.0, plan)
    assert other != first


def test_thrust_gain_estimate_converges_to_the_true_kt_in_hover() -> None:
    a = SimAdapter(seed=3, world=CALM)
    obs = _fly(a, 10.0)
    # The arm hangs from the vehicle as a payload: the gain the IMU sees is the vehicle's
    # true kt times its own mass over the flying mass (vehicle and arm).
    body_mass = a.vehicle.config.mass_kg
    true_kt = a.vehicle.thrust_gain_m_s2 * body_mass / (body_mass + a.arm.total_mass_kg)
    initial_error = abs(obs[0]["estimator.thrust_gain"] - true_kt)
    assert initial_error > 0.005  # starts from the estimator's kt_initial (0.16)
    final = [o["estimator.thrust_gain"] for o in obs[-50:]]
    mean = sum(final) / len(final)
    assert abs(mean - true_kt) < 0.1 * initial_error
    assert abs(mean - true_kt) / true_kt < 0.01


def test_contact_force_is_small_in_free_hover() -> None:
    a = SimAdapter(seed=5, world=CALM)
    obs = _fly(a, 5.0)
    weight_n = a.vehicle.config.mass_kg * 9.81
    for o in obs[-50:]:
        assert o["estimator.contact_force"] < 0.1 * weight_n
        assert o["estimator.contact_force"] == pytest.approx(math.sqrt(
            o["estimator.contact_force.x"] ** 2 + o["estimator.contact_force.y"] ** 2
            + o["estimator.contact_force.z"] ** 2))


def test_the_external_acceleration_is_the_contact_force_per_kilogram_and_planar() -> None:
    """estimator.external_acceleration.* is eq. 15's estimate itself (the flight behaviors'
    disturbance observer reads it); the world is planar, so a roll, which tilts the thrust out
    of the plane the world holds the vehicle in, shows no y force."""
    a = SimAdapter(seed=5, world=CALM)
    obs = _fly(a, 3.0)
    assert a._sent is not None
    thrust = a._sent.thrust_normalised  # the position loop's hover thrust
    roll = {"rpyt": {"roll_rad": 0.2, "pitch_rad": 0.0, "yaw_rate_rad_s": 0.0,
                     "thrust_normalised": thrust}}
    rolled = []
    for k in range(round(3.0 * RATE_HZ) + 1, round(4.0 * RATE_HZ) + 1):
        t = k / RATE_HZ
        rolled.append(dict(a.observe(t)))
        a.command(t, roll)
    mass = a.vehicle.config.mass_kg
    for o in obs[-10:] + rolled[-10:]:
        for axis in "xz":
            assert o[f"estimator.external_acceleration.{axis}"] * mass == pytest.approx(
                o[f"estimator.contact_force.{axis}"])
        assert o["estimator.external_acceleration.y"] == 0.0
        assert o["estimator.contact_force.y"] == 0.0
    assert max(abs(o["pose.roll"]) for o in rolled) > 0.1


# ---------------------------------------------------------------------- missions
def _transitions(adapter: Any) -> tuple[str, list[tuple[float, str, str]]]:
    mission = compile_file(REPO / "missions" / "preflight.yaml").mission
    assert mission is not None
    summary = run_mission(mission, adapter, until_s=20.0)
    return summary.final_state, [(t["t"], t["from"], t["to"]) for t in summary.transitions]


def test_preflight_reaches_waiting_for_go_as_on_kinematic() -> None:
    sim_final, sim_trace = _transitions(SimAdapter(world=CALM, rate_hz=RATE_HZ))
    kin_final, kin_trace = _transitions(KinematicAdapter(rate_hz=RATE_HZ))
    assert sim_final == kin_final == "waiting_for_go"
    assert sim_trace == kin_trace


def test_cli_runs_preflight_on_sim(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    summary_path = tmp_path / "summary.json"
    result = runner.invoke(app, ["run", "missions/preflight.yaml", "--adapter", "sim",
                                 "--until", "20 s", "--quiet", "--summary-json",
                                 str(summary_path)])
    assert result.exit_code == 1, result.output  # a timeout, as --until asks
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert summary["outcome"] == "timeout" and summary["final_state"] == "waiting_for_go"
    assert summary["faults"] == []


# ---------------------------------------------------------------------- arm and gripper
def test_arm_starts_hanging_still_and_its_signals_are_the_bodies() -> None:
    a = SimAdapter(seed=1, world=CALM)
    obs = _fly(a, 2.0)
    for o in obs:
        assert abs(o["arm.joint1"]) < 1e-3 and abs(o["arm.joint2"]) < 1e-3
        assert o["arm.powered"] is True and o["gripper.engaged"] is False
    q = a.arm.joint_angles_rad()
    assert (obs[-1]["arm.joint1"], obs[-1]["arm.joint2"]) == (float(q[0]), float(q[1]))
    # The world's arm: link lengths, masses and mount.
    arm = a.world_model.vehicle.arm
    assert (a.arm.l1_m, a.arm.l2_m) == arm.link_lengths_m
    assert a.arm.total_mass_kg == pytest.approx(sum(arm.link_masses_kg))
    assert a.arm.config.mount_local_m == (arm.mount_x_m, arm.mount_z_m)
    assert a.gripper.config.tolerance_m == a.world_model.vehicle.gripper.tolerance_m


def test_arm_joint_velocity_moves_the_joints_within_their_limits() -> None:
    a = SimAdapter(seed=2, world=CALM)
    obs = _fly(a, 6.0, {0.0: {"arm_joint_velocity": [0.3, 5.0]},  # q2dot is clipped to 0.7
                        1.0: {"arm_joint_velocity": [0.0, 5.0]}})
    at_1s = obs[round(1.0 * RATE_HZ)]
    assert at_1s["arm.joint1"] == pytest.approx(0.3, abs=0.05)
    assert at_1s["arm.joint2"] == pytest.approx(0.7, abs=0.07)
    cfg = a.arm.config
    for o in obs:
        assert cfg.joint_min_rad[1] - 0.01 <= o["arm.joint2"] <= cfg.joint_max_rad[1] + 0.01
    # Driven at full speed for 6 s, the elbow stops at its limit and stays there.
    assert obs[-1]["arm.joint2"] == pytest.approx(cfg.joint_max_rad[1], abs=0.01)
    assert obs[-1]["arm.joint1"] == pytest.approx(0.3, abs=0.05)  # held where it was left


def test_arm_cartesian_drives_the_end_effector_to_the_target() -> None:
    a = SimAdapter(seed=3, world=CALM)
    target = [0.40, -0.15]  # arm frame: 40 cm down from the shoulder, 15 cm behind it
    _fly(a, 4.0, {0.0: {"arm_cartesian": target}})
    assert a.arm.end_effector_arm_frame_m().tolist() == pytest.approx(target, abs=0.02)
    # An arm_joint_velocity command takes over from the Cartesian target.
    a.command(4.0, {"arm_joint_velocity": [0.0, 0.0]})
    q = a.arm.joint_angles_rad()
    for k in range(1, 26):
        a.observe(4.0 + k / RATE_HZ)
    assert a.arm.joint_angles_rad().tolist() == pytest.approx(q.tolist(), abs=0.01)


def test_arm_power_false_makes_arm_powered_false() -> None:
    a = SimAdapter(world=CALM)
    obs = _fly(a, 1.0, {0.5: {"arm_power": False}})
    assert obs[round(0.5 * RATE_HZ)]["arm.powered"] is True  # observed before the command
    assert obs[-1]["arm.powered"] is False
    assert all(m.max_force == 0.0 for m in a.arm.motors)
    a.command(1.0, {"arm_power": True})
    assert a.observe(1.02)["arm.powered"] is True


def test_bad_arm_and_gripper_commands_are_rejected() -> None:
    a = SimAdapter(world=CALM)
    a.observe(0.0)
    with pytest.raises(CommandRejected) as info:
        a.command(0.0, {"arm_joint_velocity": [1.0], "arm_cartesian": "down",
                        "arm_power": 1, "gripper": "engage"})
    assert len(info.value.problems) == 4
    assert a.arm.powered is True


def _above_package(seed: int, index: int) -> tuple[SimAdapter, float, float]:
    """A sim adapter whose vehicle starts 1.6 m up, straight above package ``index``; the
    package's x and the vehicle height at which the hanging arm's pad presses 1 cm into the
    package's mating plate."""
    w = SimAdapter(seed=seed, world=CALM).world_model
    assert w.table is not None
    package = w.packages[index]
    config = VehicleConfig(mass_kg=w.vehicle.mass_kg, moment_kg_m2=w.vehicle.inertia_kg_m2,
                           start_position_m=(package.x_m, 1.6))
    a = SimAdapter(seed=seed, world=CALM, vehicle_config=config)
    reach = (-w.vehicle.arm.mount_z_m + sum(w.vehicle.arm.link_lengths_m)
             + a.gripper.config.pad_radius_m)
    return a, package.x_m, w.table.height_m + package.height_m + reach - 0.01


def test_gripper_engages_on_the_plate_carries_the_package_and_releases_it() -> None:
    a, x, press_z = _above_package(seed=3, index=1)
    body = a.package_bodies[1]
    rest_z = body.position.y
    # The lift takes a few seconds to start: the thrust-gain estimate has to take in the
    # package's weight (the position loop has no integrator on z, as the original's).
    obs = _fly(a, 20.0, {0.0: {"position_setpoint": [x, 0.0, 1.6]},
                         6.0: {"position_setpoint": [x, 0.0, press_z]},  # pad onto the plate
                         11.0: {"position_setpoint": [x, 0.0, 1.6]},  # lift
                         17.0: {"gripper": "release"}})

    def at(t: float) -> dict[str, Any]:
        return obs[round(t * RATE_HZ)]

    assert not any(o["gripper.engaged"] for o in obs[:round(6.0 * RATE_HZ)])
    assert at(11.0)["gripper.engaged"] is True
    assert a.gripper.attach_attempts == 1 and a.gripper.attach_failures == 0
    # Attached: the package rises with the vehicle, the switch stays closed.
    assert all(o["gripper.engaged"] for o in obs[round(11.0 * RATE_HZ):round(17.0 * RATE_HZ)])
    assert at(17.0)["pose.z"] > press_z + 0.05
    # Released at 17 s: the package falls back onto the table and stays there.
    assert not a.gripper.attached and a.gripper.attached_body is None
    assert at(20.0)["gripper.engaged"] is False
    assert body.position.y == pytest.approx(rest_z, abs=5e-3)
    assert body.position.x == pytest.approx(x, abs=0.02)


def test_attach_failure_probability_one_never_attaches(tmp_path: Path) -> None:
    source = CALM.read_text(encoding="utf-8")
    assert "faults:" not in source
    world = tmp_path / "always_fails.yaml"
    world.write_text(source + "faults: {attach_failure_probability: 1}\n", encoding="utf-8")
    w = SimAdapter(seed=3, world=world).world_model
    assert w.faults.attach_failure_probability == 1.0
    assert w.table is not None
    package = w.packages[1]
    config = VehicleConfig(mass_kg=w.vehicle.mass_kg, moment_kg_m2=w.vehicle.inertia_kg_m2,
                           start_position_m=(package.x_m, 1.6))
    a = SimAdapter(seed=3, world=world, vehicle_config=config)
    reach = (-w.vehicle.arm.mount_z_m + sum(w.vehicle.arm.link_lengths_m)
             + a.gripper.config.pad_radius_m)
    press_z = w.table.height_m + package.height_m + reach - 0.01
    obs = _fly(a, 13.0, {0.0: {"position_setpoint": [package.x_m, 0.0, 1.6]},
                         6.0: {"position_setpoint": [package.x_m, 0.0, press_z]}})
    assert obs[-1]["gripper.engaged"] is True  # the switch is closed on the plate...
    assert a.gripper.attach_attempts >= 1 and not a.gripper.attached  # ...but it failed
    faults = a.chance_faults()  # what a campaign reports of it
    assert faults["attach_failures"] == faults["attach_attempts"] == a.gripper.attach_attempts
    assert faults["frames_dropped"] >= 0 and "adhesion_attempts" not in faults


def test_same_seed_gives_identical_observations_with_the_arm() -> None:
    plan: dict[float, dict[str, Any]] = {
        0.0: {"position_setpoint": [0.2, 0.0, 1.7], "arm_joint_velocity": [0.4, -0.6]},
        1.0: {"arm_cartesian": [0.35, 0.2]},
        2.0: {"arm_power": False}, 2.5: {"arm_power": True, "gripper": "release"},
        3.0: {"arm_joint_velocity": [-0.3, 0.3]}}
    first = _fly(SimAdapter(seed=7, world=CALM), 4.0, plan)
    second = _fly(SimAdapter(seed=7, world=CALM), 4.0, plan)
    assert first == second
    assert len({(o["arm.joint1"], o["arm.joint2"]) for o in first}) > 100  # the arm moved


# ---------------------------------------------------------------------- landed start
def test_default_world_starts_landed_on_its_gear_with_the_arm_folded() -> None:
    a = SimAdapter(seed=1)
    assert a.landed_at_start
    obs = _fly_raw(a, 2.0)
    last = obs[-1]
    assert last["autopilot.armed"] is False and last["autopilot.sdk_mode"] is True
    assert last["pose.z"] == pytest.approx(LANDED_HEIGHT_M, abs=2e-3)  # resting, not sinking
    assert last["speed"] < 1e-3
    assert (last["arm.joint1"], last["arm.joint2"]) == pytest.approx(ARM_FOLDED_RAD, abs=0.01)
    # The home pad's marker is what the nose camera sees from the ground.
    assert [d["id"] for d in last["camera.detections"]] == [30]
    # Every part of the folded arm is above the ground.
    for link in (a.arm.link1, a.arm.link2):
        for shape in link.shapes:
            assert shape.cache_bb().bottom > 0.05


def test_motors_arm_and_thrust_lift_off_from_the_ground() -> None:
    a = SimAdapter(seed=1)
    a.observe(0.0)
    a.command(0.0, {"motors": "arm", "rpyt": {"roll_rad": 0.0, "pitch_rad": 0.0,
                                              "yaw_rate_rad_s": 0.0, "thrust_normalised": 65.0}})
    obs = a.observe(1.0)
    assert obs["autopilot.armed"] is True and obs["pose.z"] > LANDED_HEIGHT_M + 0.1
    a.command(1.0, {"motors": "disarm"})
    for k in range(1, 101):
        obs = a.observe(1.0 + k / 50)
    assert obs["autopilot.armed"] is False
    assert obs["pose.z"] == pytest.approx(LANDED_HEIGHT_M, abs=0.02)  # fell back onto its gear
    with pytest.raises(CommandRejected, match='motors must be "arm" or "disarm"'):
        a.command(3.0, {"motors": "on"})


def _fly_raw(a: SimAdapter, until_s: float) -> list[dict[str, Any]]:
    return [dict(a.observe(k / RATE_HZ)) for k in range(round(until_s * RATE_HZ) + 1)]


# ---------------------------------------------------------------------- sensors
def test_depth_points_lie_on_the_wall_region_of_interest() -> None:
    a = SimAdapter(seed=1, world=REPO / "tests" / "worlds" / "wall_airborne.yaml")
    wall = a.world_model.wall
    assert wall is not None
    points = a.observe(0.0)["depth.points"]
    assert len(points) > 30
    xyz = np.array([[p["x"], p["y"], p["z"]] for p in points])
    normal, offset, rms = fit_plane(xyz)
    assert abs(abs(normal[0]) - 1.0) < 0.01  # the wall's plane, x = const
    z_mid = (wall.roi.z_min_m + wall.roi.z_max_m) / 2
    x_mid = (offset - normal[2] * z_mid) / normal[0]  # the fitted plane at the region's middle
    assert abs(x_mid - wall.x_m) < 0.005 and rms < 0.01
    assert xyz[:, 2].min() >= wall.roi.z_min_m - 0.01
    assert xyz[:, 2].max() <= wall.roi.z_max_m + 0.01
    # No wall, no points.
    assert SimAdapter(world=CALM).observe(0.0)["depth.points"] == ()


def test_rendered_camera_mode_agrees_with_the_analytic_one() -> None:
    analytic = SimAdapter(seed=1, world=CALM).observe(0.0)["camera.detections"]
    rendered = SimAdapter(seed=1, world=CALM, camera_mode="rendered").observe(0.0)[
        "camera.detections"]
    common = {d["id"] for d in analytic} & {d["id"] for d in rendered}
    assert {11, 12} <= common
    by_id = {d["id"]: d for d in rendered}
    for d in analytic:
        if d["id"] in common and d["distance"] < 1.5:  # the packages below, not the shelf
            r = by_id[d["id"]]
            # 1.5 cm: these 5 cm markers lie flat 0.9-1.1 m away, seen 60 degrees off their
            # normal, where solvePnP's depth is at its weakest (tests/test_camera.py holds
            # the two modes within 1 cm on a square-on static scene).
            assert math.dist((d["x"], d["y"], d["z"]), (r["x"], r["y"], r["z"])) < 0.015
    with pytest.raises(AdapterError, match="unknown camera mode 'fisheye'"):
        SimAdapter(camera_mode="fisheye")


# ---------------------------------------------------------------------- arm load on the hover
def test_moving_the_arm_does_not_push_the_hover_off() -> None:
    """The autopilot's disturbance observer cancels the arm's shifting weight (without it the
    vehicle drifted tens of centimetres while the arm was bent)."""
    a = SimAdapter(seed=1, world=CALM)
    obs = _fly(a, 12.0, {1.0: {"arm_cartesian": [0.05, 0.5]}, 6.0: {"arm_cartesian": [0.4, 0.0]}})
    assert abs(obs[-1]["arm.joint1"] - obs[0]["arm.joint1"]) > 0.5  # the arm did move
    assert max(abs(o["pose.x"]) for o in obs) < 0.03
    assert max(abs(o["pose.z"] - 1.5) for o in obs[round(2 * RATE_HZ):]) < 0.04


def test_the_sensor_payload_is_held_forward_in_a_level_hover() -> None:
    a = SimAdapter(seed=1, world=REPO / "tests" / "worlds" / "wall_airborne.yaml")
    assert a.payload_body is not None and a.adhesive is not None
    assert a.gripper.attached_body is a.payload_body
    obs = _fly(a, 4.0)
    assert (obs[-1]["arm.joint1"], obs[-1]["arm.joint2"]) == pytest.approx(ARM_FORWARD_RAD,
                                                                           abs=0.05)
    assert max(abs(o["pose.x"]) for o in obs) < 0.02
    assert max(abs(o["pose.pitch"]) for o in obs) < 0.03
    tip_x = a.payload_body.position.x - a.vehicle.body.position.x
    assert tip_x == pytest.approx(0.55 + 0.015 + 0.03, abs=0.02)  # at the end of the arm


def test_estimator_command_sets_the_mixing_gain_and_resets_the_contact_force() -> None:
    a = SimAdapter(seed=1, world=CALM)
    a.schedule_faults([Fault("external_force", 0.5, 3.0, {"x": 5.0})])
    _fly(a, 2.0)
    assert a.contact_force.estimate_world_m_s2[0] > 1.0
    default = a.thrust_gain.mixing_gain
    a.command(2.0, {"estimator": {"thrust_gain": "freeze", "contact_force": "reset"}})
    assert a.thrust_gain.mixing_gain == 0.0
    assert float(np.linalg.norm(a.contact_force.estimate_world_m_s2)) == 0.0
    a.command(2.0, {"estimator": {"thrust_gain": "pickup"}})
    assert a.thrust_gain.mixing_gain == a.thrust_gain.config.pickup_mixing_gain
    a.command(2.0, {"estimator": {"thrust_gain": "default"}})
    assert a.thrust_gain.mixing_gain == default
    for bad in ({"thrust_gain": "melt"}, {"contact_force": "keep"}, {}, "freeze"):
        with pytest.raises(CommandRejected, match="estimator"):
            a.command(2.0, {"estimator": bad})
