"""The kinematic adapter as a double of the sim: every shipped mission ends in the same state
on both (the kinematic given the world the sim flies), and the model's parts one by one: the
autopilot model (pitch, thrust gain, motors, the ground), the arm, the gripper and placing, the
wall's contact force and adhesive, the camera and depth sensor, determinism, no import inside
a tick, and clear refusals (unknown commands, faults)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from collections.abc import Callable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from missionlang.adapters.base import AdapterError, CommandRejected
from missionlang.adapters.kinematic import COMMANDS, KinematicAdapter, KinematicConfig
from missionlang.adapters.kinematic import config as kconfig
from missionlang.adapters.kinematic import perception as kperception
from missionlang.adapters.kinematic import scene as kscene
from missionlang.cli.app import app
from missionlang.compiler import compile_file
from missionlang.control.acceleration import rpyt_from_acceleration
from missionlang.faults import Fault
from missionlang.runner import run_mission

REPO = Path(__file__).resolve().parent.parent
MISSIONS = sorted((REPO / "missions").glob("*.yaml"))
DT = 0.02
#: Where the kinematic double does not reach the sim's final state, and why (kept honest:
#: each is an xfail(strict), so a change that makes them agree fails until this is updated).
KNOWN_MISMATCHES: dict[str, str] = {}


# ---------------------------------------------------------------------- helpers
def _mission(path: Path) -> Any:
    mission = compile_file(path).mission
    assert mission is not None, path
    return mission


def _sim_world(mission: Any) -> Path:
    """The world `missionlang run MISSION` flies on the sim: the mission's own when it names
    the sim, else the sim's default world."""
    from missionlang.adapters.sim import DEFAULT_WORLD

    if mission.world is not None and mission.adapter == "sim":
        return Path(mission.world)
    return Path(DEFAULT_WORLD)


@cache
def _run(path: Path, adapter: str, seed: int = 0) -> tuple[str, str, float]:
    """(outcome, final state, sim time) of ``path`` on ``adapter``, as `missionlang run`
    (the sim with its world; the kinematic with ``--world`` the sim's world)."""
    mission = _mission(path)
    world = _sim_world(mission)
    if adapter == "sim":
        from missionlang.adapters.sim import SimAdapter

        a: Any = SimAdapter(seed=seed, world=world, rate_hz=mission.rate_hz)
    else:
        a = KinematicAdapter(seed=seed, world=world, rate_hz=mission.rate_hz)
    summary = run_mission(mission, a, seed=seed, telemetry_hz=0.0)
    return summary.outcome.value, summary.final_state, summary.sim_time_s


def _world(tmp_path: Path, body: str, name: str = "w.yaml") -> Path:
    path = tmp_path / name
    path.write_text("world: 1\nname: test\n" + textwrap.dedent(body), encoding="utf-8")
    return path


VEHICLE = """\
vehicle:
  mass: 3.2 kg
  inertia: 0.09 kg*m^2
  arm: {link_lengths: [30 cm, 25 cm], link_masses: [45 g, 35 g], mount: {x: 0 cm, z: -10 cm}}
  gripper: {tolerance: 2 cm}
wind: {x: 0 m/s, z: 0 m/s, gust_std: 0 m/s}
"""
WALL = VEHICLE + """\
start: {x: 0 m, z: 1.5 m}
wall:
  x: 1.0 m
  roi: {z_min: 1.2 m, z_max: 1.6 m}
  payload: {mass: 90 g, force_threshold: 3 N, dwell_time: 500 ms, hold_force: 15 N}
"""
SHELF = VEHICLE + """\
start: {x: 0 m, z: 1.5 m}
table: {x: 1.2 m, height: 75 cm, length: 1.2 m}
packages:
  - {name: red, marker_id: 11, mass: 150 g, x: 0.85 m, length: 12 cm, height: 8 cm,
     destination: 21, mating_plate: {width: 6 cm}}
shelf:
  slots:
    - {marker_id: 21, x: 3.0 m, z: 1.1 m, width: 20 cm}
"""
LANDED = VEHICLE + "start: {x: 0 m, z: 0 m, pad_marker_id: 30}\n"


def _rpyt(roll: float, pitch: float, thrust: float, yaw_rate: float = 0.0) -> dict[str, Any]:
    return {"rpyt": {"roll_rad": roll, "pitch_rad": pitch, "yaw_rate_rad_s": yaw_rate,
                     "thrust_normalised": thrust}}


def _fly(a: KinematicAdapter, t0: float, duration: float,
         accel_x: Callable[[float], float], z_ref: float = 1.5) -> list[Mapping[str, Any]]:
    """Fly with rpyt: the world acceleration ``accel_x(t)`` along x, a PD hold of ``z_ref``,
    the thrust from the published thrust gain (as the flight behaviors do)."""
    out = []
    k0 = round(t0 / DT)
    for k in range(k0, k0 + round(duration / DT)):
        t = k * DT
        o = a.observe(t)
        out.append(o)
        az = 4.0 * (z_ref - o["pose.z"]) - 4.0 * o["velocity.z"]
        roll, pitch, thrust = rpyt_from_acceleration((accel_x(t), 0.0, az), o["pose.yaw"])
        a.command(t, _rpyt(roll, pitch, thrust / o["estimator.thrust_gain"]))
    return out


def _hold(a: KinematicAdapter, t0: float, duration: float, command: Mapping[str, Any] | None
          = None) -> list[Mapping[str, Any]]:
    out = []
    k0 = round(t0 / DT)
    for k in range(k0, k0 + round(duration / DT)):
        out.append(a.observe(k * DT))
        a.command(k * DT, command or {})
    return out


# ---------------------------------------------------------------------- the shipped missions
def test_every_shipped_mission_is_compared() -> None:
    assert {p.stem for p in MISSIONS} >= {"hover_land", "pick_place", "pick_place_no_recovery",
                                         "preflight", "sensor_place", "visual_servo",
                                         "waypoint_tour"}
    assert set(KNOWN_MISMATCHES) <= {p.stem for p in MISSIONS}


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.parametrize("path", [
    pytest.param(p, marks=pytest.mark.xfail(reason=KNOWN_MISMATCHES[p.stem], strict=True))
    if p.stem in KNOWN_MISMATCHES else p for p in MISSIONS], ids=lambda p: p.stem)
def test_shipped_mission_ends_as_on_the_sim(path: Path) -> None:
    kin_outcome, kin_state, kin_time = _run(path, "kinematic")
    sim_outcome, sim_state, sim_time = _run(path, "sim")
    assert (kin_outcome, kin_state) == (sim_outcome, sim_state), (
        f"kinematic {kin_outcome} in {kin_state} at {kin_time:g} s, sim {sim_outcome} in "
        f"{sim_state} at {sim_time:g} s")


@pytest.mark.slow
def test_pick_place_on_the_kinematic_places_every_package() -> None:
    mission = _mission(REPO / "missions" / "pick_place.yaml")
    a = KinematicAdapter(world=_sim_world(mission), rate_hz=mission.rate_hz)
    summary = run_mission(mission, a, telemetry_hz=0.0)
    assert summary.final_state == "done"
    assert a.placed_packages() == {"red": True, "green": True, "blue": True}
    faults = a.chance_faults()
    assert faults["attach_attempts"] >= 3 and faults["frames_dropped"] >= 0


def test_cli_runs_a_mission_on_the_kinematic_with_a_sim_world(tmp_path: Path) -> None:
    out = tmp_path / "summary.json"
    result = CliRunner().invoke(app, [
        "run", str(REPO / "missions" / "hover_land.yaml"), "--adapter", "kinematic", "--world",
        str(REPO / "missions" / "worlds" / "table_shelf.yaml"), "--summary-json", str(out),
        "--quiet"])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["final_state"] == "on_ground" and data["faults"] == []


@pytest.mark.parametrize(("mission", "final"), [("sensor_place", "done"),
                                              ("visual_servo", "on_ground")])
def test_cli_gives_the_double_the_world_the_sim_would_fly(tmp_path: Path, mission: str,
                                                        final: str) -> None:
    """Without --world: the mission's own world (sensor_place's wall), or the sim's default
    world when it names none (visual_servo's table and shelf), as the sim would fly."""
    out = tmp_path / "summary.json"
    result = CliRunner().invoke(app, [
        "run", str(REPO / "missions" / f"{mission}.yaml"), "--adapter", "kinematic",
        "--summary-json", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text(encoding="utf-8"))["final_state"] == final


# ---------------------------------------------------------------------- the constants
def test_the_sims_constants_are_the_doubles() -> None:
    from missionlang.adapters import sim
    from missionlang.sim.arm_body import ArmBodyConfig
    from missionlang.sim.gripper import GripperConfig
    from missionlang.sim.wind import WindConfig

    assert kconfig.LANDED_HEIGHT_M == pytest.approx(sim.LANDED_HEIGHT_M)
    assert (kconfig.ARM_START_RAD, kconfig.ARM_FOLDED_RAD, kconfig.ARM_FORWARD_RAD) == (
        sim.ARM_START_RAD, sim.ARM_FOLDED_RAD, sim.ARM_FORWARD_RAD)
    arm = ArmBodyConfig()
    assert (kconfig.JOINT_MIN_RAD, kconfig.JOINT_MAX_RAD, kconfig.JOINT_SPEED_RAD_S) == (
        arm.joint_min_rad, arm.joint_max_rad, arm.max_joint_speed_rad_s)
    assert kconfig.LINEAR_DRAG_KG_S == WindConfig().linear_drag_kg_s
    g = GripperConfig()
    assert (kscene.PAD_RADIUS_M, kscene.CONTACT_SLOP_M, kscene.REARM_AFTER_RELEASE_S) == (
        g.pad_radius_m, g.contact_slop_m, g.rearm_after_release_s)
    cam = sim.SimCameraConfig()
    assert kperception.CAMERA_SIZE_PX == (cam.width_px, cam.height_px)
    assert (kperception.CAMERA_FOV_RAD, kperception.CAMERA_TILT_RAD) == (
        cam.horizontal_fov_rad, cam.tilt_down_rad)
    assert kperception.CAMERA_MOUNT_M == (cam.mount_forward_m, cam.mount_up_m)
    assert (kperception.CAMERA_RATE_HZ, kperception.PACKAGE_MARKER_M,
            kperception.SLOT_MARKER_M) == (cam.rate_hz, cam.package_marker_side_m,
                                           cam.slot_marker_side_m)
    assert kperception.CAMERA_SEED_SALT == sim._CAMERA_SEED_SALT
    assert (kperception.DEPTH_RATE_HZ, kperception.DEPTH_MAX_POINTS,
            kperception.ROI_WIDTH_M) == (sim._DEPTH_RATE_HZ, sim._DEPTH_MAX_POINTS,
                                         sim._ROI_WIDTH_M)
    assert (kperception.PAD_AHEAD_M, kperception.SLOT_LABEL_HEIGHT_M) == (
        sim._PAD_AHEAD_M, sim._SLOT_LABEL_HEIGHT_M)
    assert kscene.PAYLOAD_SIDE_M == sim._PAYLOAD_SIDE_M


def test_it_takes_every_command_of_the_sim() -> None:
    from missionlang.adapters.sim import COMMANDS as SIM_COMMANDS

    assert SIM_COMMANDS <= COMMANDS
    assert {"velocity_setpoint", "arm_joints"} <= COMMANDS  # and keeps its own


# ---------------------------------------------------------------------- vehicle
def test_disarmed_on_the_ground_it_stays_on_the_ground(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, LANDED))
    first = a.observe(0.0)
    assert first["pose.z"] == pytest.approx(0.31) and first["autopilot.armed"] is False
    trace = _hold(a, 0.0, 2.0, _rpyt(0.0, 0.1, 100.0))  # full thrust, motors off
    assert all(o["pose.z"] == first["pose.z"] and o["speed"] == 0.0 for o in trace)
    assert all(o["autopilot.armed"] is False and o["pose.pitch"] == 0.0 for o in trace)
    a.command(2.0, {"motors": "arm"})
    hover = 9.81 / a.observe(2.0)["estimator.thrust_gain"]
    lift = _hold(a, 2.0, 1.0, _rpyt(0.0, 0.0, 1.2 * hover))
    assert lift[-1]["autopilot.armed"] is True and lift[-1]["pose.z"] > 0.35
    a.command(3.0, {"motors": "disarm"})
    down = _hold(a, 3.0, 2.0, _rpyt(0.0, 0.0, hover))
    assert down[-1]["pose.z"] == pytest.approx(0.31) and down[-1]["speed"] == 0.0
    assert down[-1]["autopilot.armed"] is False


def test_positive_pitch_accelerates_towards_plus_x(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, WALL.replace("x: 1.0 m", "x: 9.0 m")))
    kt = a.observe(0.0)["estimator.thrust_gain"]
    pitch = 0.1
    trace = _hold(a, 0.0, 2.0, _rpyt(0.0, pitch, 9.81 / math.cos(pitch) / kt))
    last = trace[-1]
    assert last["pose.pitch"] == pytest.approx(pitch, abs=1e-3)  # the attitude followed
    assert last["velocity.x"] > 0.8 and last["pose.x"] > 0.5
    assert abs(last["velocity.z"]) < 0.05  # the thrust was the hover thrust for the tilt
    assert last["pose.y"] == 0.0 and last["pose.roll"] == 0.0
    back = KinematicAdapter(world=_world(tmp_path, WALL.replace("x: 1.0 m", "x: 9.0 m"),
                                         "v.yaml"))
    assert _hold(back, 0.0, 1.0, _rpyt(0.0, -pitch, 9.81 / kt))[-1]["velocity.x"] < -0.3


def test_the_thrust_gain_is_the_loaded_vehicles_and_freezes(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, WALL))
    o = a.observe(0.0)
    mass = 3.2 + 0.045 + 0.035 + 0.09  # the body, the links, the payload it holds
    assert o["estimator.thrust_gain"] == pytest.approx(0.18 * 3.2 / mass)
    hover = _hold(a, 0.0, 3.0, _rpyt(0.0, 0.0, 9.81 / o["estimator.thrust_gain"]))
    assert abs(hover[-1]["pose.z"] - 1.5) < 1e-9  # the published gain is the true one
    a.command(3.0, {"estimator": {"thrust_gain": "freeze"}})
    a.command(3.0, {"gripper": "release"})  # the payload drops: the vehicle is lighter
    after = a.observe(3.02)
    assert after["estimator.thrust_gain"] == o["estimator.thrust_gain"]  # frozen
    a.command(3.02, {"estimator": {"thrust_gain": "default"}})
    assert a.observe(3.04)["estimator.thrust_gain"] == pytest.approx(
        0.18 * 3.2 / (mass - 0.09))
    with pytest.raises(CommandRejected, match="pickup, freeze or default"):
        a.command(3.04, {"estimator": {"thrust_gain": "reset"}})


def test_setpoint_modes_still_work_in_a_sim_world(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, SHELF))
    trace = _hold(a, 0.0, 6.0, {"position_setpoint": [1.0, 0.0, 2.0]})
    assert trace[-1]["pose.x"] == pytest.approx(1.0, abs=1e-3)
    assert trace[-1]["pose.z"] == pytest.approx(2.0, abs=1e-3)
    assert trace[-1]["tracking.error"] == pytest.approx(0.0, abs=1e-3)


# ---------------------------------------------------------------------- arm
def test_arm_joint_velocity_moves_the_joints_within_the_limits(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, LANDED))
    q0 = a.observe(0.0)
    assert (q0["arm.joint1"], q0["arm.joint2"]) == kconfig.ARM_FOLDED_RAD  # landed: folded
    a.command(0.0, {"arm_joint_velocity": [-0.5, 9.0]})  # the second is clipped to 0.7
    q = a.observe(1.0)
    assert q["arm.joint1"] == pytest.approx(math.pi / 2 - 0.5)
    assert q["arm.joint2"] == pytest.approx(-(math.pi - 0.05) + 0.7)
    later = a.observe(20.0)
    assert later["arm.joint2"] == pytest.approx(math.pi - 0.05)  # stopped at the limits
    assert later["arm.joint1"] == pytest.approx(-math.pi)
    a.command(20.0, {"arm_power": False, "arm_joint_velocity": [0.5, -0.5]})
    off = a.observe(21.0)
    assert off["arm.powered"] is False
    assert (off["arm.joint1"], off["arm.joint2"]) == (later["arm.joint1"], later["arm.joint2"])
    a.command(21.0, {"arm_power": True})
    on = a.observe(22.0)  # the last command goes on with the power back
    assert on["arm.joint2"] == pytest.approx(math.pi - 0.05 - 0.5)
    assert on["arm.joint1"] == pytest.approx(-math.pi + 0.5)


def test_arm_cartesian_brings_the_end_effector_there(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, LANDED))
    a.observe(0.0)
    a.command(0.0, {"arm_cartesian": [0.18, 0.51]})  # from folded to the pick pose
    for k in range(1, 301):  # the controller runs at the mission rate, in observe
        o = a.observe(k * DT)
        a.command(k * DT, {})
    l1, l2 = 0.30, 0.25  # the world's links (the arm frame: x down, z forward)
    q1, q2 = o["arm.joint1"], o["arm.joint2"]
    x = l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
    z = l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
    assert math.dist((x, z), (0.18, 0.51)) < 0.02
    assert a.end_effector()[1] == pytest.approx(0.31 - 0.10 - 0.18, abs=0.02)


def test_an_arm_cartesian_target_given_again_after_joint_commands_moves_again(
        tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, LANDED))
    a.observe(0.0)
    a.command(0.0, {"arm_cartesian": [0.18, 0.51]})
    a.observe(0.02)
    a.command(0.02, {"arm_joint_velocity": [0.0, 0.0]})  # stop the joints
    q = a.observe(0.04)
    a.command(0.04, {"arm_cartesian": [0.18, 0.51]})  # the same target, the same joints
    moved = a.observe(0.5)
    assert (moved["arm.joint1"], moved["arm.joint2"]) != (q["arm.joint1"], q["arm.joint2"])


# ---------------------------------------------------------------------- gripper, placing
def test_a_package_gripped_and_released_on_its_slot_counts_as_placed(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, SHELF))
    # Arm at a right angle: the pad 30 cm ahead of and 35 cm below the centre.
    a.command(0.0, {"arm_joints": [math.pi / 2, -math.pi / 2]})
    t = 0.0
    top = 0.75 + 0.08  # the package's plate, on the table
    for target, seconds in (([0.55, 0.0, 1.6], 5.0), ([0.55, 0.0, top + 0.35 + 0.015], 4.0)):
        trace = _hold(a, t, seconds, {"position_setpoint": target})
        t += seconds
    assert trace[-1]["gripper.engaged"] is True  # the pad landed on the plate: attached
    assert a.chance_faults()["attach_attempts"] == 1
    assert a.placed_packages() == {"red": False}
    # Up, over the slot's board (x 3 m, z 1.1 m), the package's bottom 1 cm above it.
    for target, seconds in (([0.55, 0.0, 1.9], 4.0), ([2.7, 0.0, 1.9], 6.0),
                            ([2.7, 0.0, 1.1 + 0.095 + 0.01 + 0.35], 4.0)):
        trace = _hold(a, t, seconds, {"position_setpoint": target})
        t += seconds
    assert trace[-1]["gripper.engaged"] is True and a.placed_packages() == {"red": False}
    a.command(t, {"gripper": "release"})
    assert a.placed_packages() == {"red": True}
    after = _hold(a, t, 2.0, {"position_setpoint": [2.4, 0.0, 1.9]})
    assert after[-1]["gripper.engaged"] is False and a.placed_packages() == {"red": True}


def test_a_package_let_go_off_its_slot_is_not_placed(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, SHELF))
    a.command(0.0, {"arm_joints": [math.pi / 2, -math.pi / 2]})
    _hold(a, 0.0, 5.0, {"position_setpoint": [0.55, 0.0, 1.6]})
    _hold(a, 5.0, 4.0, {"position_setpoint": [0.55, 0.0, 0.83 + 0.365]})
    _hold(a, 9.0, 4.0, {"position_setpoint": [1.9, 0.0, 1.6]})  # over the floor
    a.command(13.0, {"gripper": "release"})
    body = a.scene.packages[0] if a.scene is not None else None
    assert body is not None and body.z == pytest.approx(0.04)  # on the ground
    assert a.placed_packages() == {"red": False}


def test_an_attach_failure_is_drawn_from_the_seed(tmp_path: Path) -> None:
    world = _world(tmp_path, SHELF + "faults: {attach_failure_probability: 1.0}\n")
    a = KinematicAdapter(world=world)
    a.command(0.0, {"arm_joints": [math.pi / 2, -math.pi / 2]})
    _hold(a, 0.0, 5.0, {"position_setpoint": [0.55, 0.0, 1.6]})
    trace = _hold(a, 5.0, 4.0, {"position_setpoint": [0.55, 0.0, 0.83 + 0.365]})
    assert trace[-1]["gripper.engaged"] is True  # the switch: the pad is on the plate
    up = _hold(a, 9.0, 3.0, {"position_setpoint": [0.55, 0.0, 1.6]})
    assert up[-1]["gripper.engaged"] is False  # the magnet did not hold
    assert a.chance_faults()["attach_failures"] == 1


# ---------------------------------------------------------------------- wall, payload
def _pressed(tmp_path: Path) -> tuple[KinematicAdapter, list[Mapping[str, Any]]]:
    a = KinematicAdapter(world=_world(tmp_path, WALL))
    assert a.observe(0.0)["gripper.engaged"] is True  # it starts holding the payload
    approach = _fly(a, 0.0, 3.0, lambda t: 0.3)
    press = _fly(a, 3.0, 2.0, lambda t: 2.4)
    return a, approach + press


def test_pressing_into_the_wall_makes_a_negative_contact_force(tmp_path: Path) -> None:
    a, trace = _pressed(tmp_path)
    free = trace[:50]
    assert all(abs(o["estimator.contact_force.x"]) < 0.2 for o in free)
    last = trace[-1]
    mass = 3.2 + 0.08 + 0.09
    assert last["estimator.contact_force.x"] == pytest.approx(-2.4 * mass, rel=0.05)
    assert last["estimator.contact_force"] >= -last["estimator.contact_force.x"]
    assert abs(last["velocity.x"]) < 0.01  # the wall stopped it
    front = last["pose.x"] + 0.55 * math.cos(last["pose.pitch"]) \
        - 0.10 * math.sin(last["pose.pitch"]) + 0.015 + 0.06
    assert front == pytest.approx(1.0, abs=0.01)  # the payload's face at the wall
    assert a.chance_faults()["adhesion_attempts"] == 1  # pressed over 3 N for 0.5 s


def test_an_adhered_sensor_pulled_back_gives_a_positive_force(tmp_path: Path) -> None:
    a, _ = _pressed(tmp_path)
    # Turn the push round gently (as check_adhesion ramps it), then pull with 0.3 m/s^2.
    pull = _fly(a, 5.0, 3.0, lambda t: 2.4 - 2.7 * min(1.0, (t - 5.0) / 1.5))
    assert pull[-1]["estimator.contact_force.x"] > 0.6  # held back: the sensor sticks
    assert pull[-1]["gripper.engaged"] is True
    a.command(8.0, {"gripper": "release"})
    away = _fly(a, 8.0, 2.0, lambda t: -0.3)
    assert away[-1]["gripper.engaged"] is False
    assert away[-1]["pose.x"] < pull[-1]["pose.x"] - 0.1  # free to leave
    assert a.scene is not None and a.scene.payload is not None
    assert a.scene.payload.x + 0.03 == pytest.approx(1.0, abs=0.01)  # left on the wall


def test_a_sensor_that_did_not_stick_comes_away(tmp_path: Path) -> None:
    text = WALL.replace("hold_force: 15 N}", "hold_force: 15 N, failure_probability: 1}")
    a = KinematicAdapter(world=_world(tmp_path, text))
    _fly(a, 0.0, 3.0, lambda t: 0.3)
    _fly(a, 3.0, 2.0, lambda t: 2.4)
    pull = _fly(a, 5.0, 3.0, lambda t: 2.4 - 2.7 * min(1.0, (t - 5.0) / 1.5))
    assert a.chance_faults()["adhesion_failures"] == 1
    assert pull[-1]["estimator.contact_force.x"] < 0.2  # nothing holds it back
    assert pull[-1]["velocity.x"] < -0.1


def test_the_depth_sensor_sees_the_wall_and_the_plane_fit_finds_it(tmp_path: Path) -> None:
    from missionlang_behaviors._manipulation import fit_surface

    a = KinematicAdapter(world=_world(tmp_path, WALL))
    frames = [a.observe(k * DT)["depth.points"] for k in range(0, 30)]
    distinct = {id(f) for f in frames}
    assert len(distinct) == 3  # 5 Hz: frames at 0, 0.2, 0.4 s, held in between
    points = frames[-1]
    assert 12 <= len(points) <= 200
    plane = fit_surface(points, (0.0, 0.0, 1.5))
    assert plane is not None
    assert plane.normal[0] == pytest.approx(-1.0, abs=1e-3)  # facing the vehicle
    assert plane.centroid[0] == pytest.approx(1.0, abs=0.01)
    assert 1.2 <= plane.centroid[2] <= 1.6


def test_the_camera_sees_the_pad_marker_from_the_ground(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, LANDED))
    o = a.observe(0.0)
    assert o["camera.markers_visible"] == 1
    (record,) = o["camera.detections"]
    assert record["id"] == 30 and set(record) == {"id", "x", "y", "z", "yaw", "distance",
                                                  "age"}
    assert record["x"] == pytest.approx(0.70, abs=0.02)
    assert record["z"] == pytest.approx(0.0, abs=0.02)
    held = a.observe(0.06)["camera.detections"]
    assert held[0]["age"] == pytest.approx(0.06)  # 10 Hz, held between frames


def test_the_camera_sees_what_the_sims_analytic_camera_sees() -> None:
    """The double's pure-Python camera against the sim's AnalyticCamera, noise-free, on random
    poses over the table and at the shelf with the packages on their slots (labels and package
    markers hiding one another)."""
    import random

    import numpy as np

    from missionlang.sim.camera import AnalyticCamera, Marker, PinholeIntrinsics

    a = KinematicAdapter(world=REPO / "missions" / "worlds" / "table_shelf.yaml")
    assert a._perception is not None and a.scene is not None and a.world_model is not None
    per, sim_camera = a._perception, AnalyticCamera(
        PinholeIntrinsics.from_fov(640, 480, math.radians(60.0)))
    rng = random.Random(7)
    occluded = 0
    for placed in (False, True):
        if placed:
            assert a.world_model.shelf is not None
            slots = {s.marker_id: s for s in a.world_model.shelf.slots}
            for body, dx in zip(a.scene.packages, (0.04, 0.0, -0.03), strict=True):
                slot = slots[body.destination]  # type: ignore[index]
                body.x, body.z = slot.x_m + dx, slot.z_m + body.half_z
        specs = per.markers()
        markers = []
        for marker_id, side, centre, x, y, z in specs:
            pose = np.eye(4)
            pose[:3, :3] = np.column_stack([x, y, z])
            pose[:3, 3] = centre
            markers.append(Marker(marker_id, side, pose))
        for _ in range(250):
            p = [rng.uniform(1.5 if placed else -0.5, 3.0), rng.uniform(-0.05, 0.05),
                 rng.uniform(0.5, 2.4)]
            attitude = (rng.gauss(0.0, 0.03), rng.uniform(-0.4, 0.4), rng.gauss(0.0, 0.05))
            pose = per.camera_pose(p, attitude)
            eye, cx, cy, cz = pose
            t_w_c = np.eye(4)
            t_w_c[:3, :3] = np.column_stack([cx, cy, cz])
            t_w_c[:3, 3] = eye
            ours = {m[0] for m, _ in per.camera._visible(pose, specs)}
            theirs = {m.marker_id for m in markers if sim_camera.visible(m, markers, t_w_c)}
            assert ours == theirs, (p, attitude)
            occluded += len({m.marker_id for m in markers
                             if sim_camera.visible(m, [m], t_w_c)} - theirs)
    assert occluded > 20  # the occlusion test was exercised


# ---------------------------------------------------------------------- rules
def test_unknown_commands_and_faults_are_refused_clearly(tmp_path: Path) -> None:
    a = KinematicAdapter(world=_world(tmp_path, SHELF))
    with pytest.raises(CommandRejected) as info:
        a.command(0.0, {"warp": 9, "gripper": "engage", "motors": "on",
                        "rpyt": {"roll_rad": 0.0}})
    problems = info.value.problems
    assert any("no command 'warp'" in p for p in problems)
    assert any("gripper must be \"release\" in a sim world" in p for p in problems)
    assert any("motors must be" in p for p in problems)
    assert any("rpyt must be a mapping" in p for p in problems)
    for kind in ("marker_lost", "imu_nan", "grasp_fails"):
        args = {"marker": 11} if kind == "marker_lost" else {}
        with pytest.raises(AdapterError, match=f"cannot inject the fault '{kind}'") as err:
            a.schedule_faults([Fault(kind, 1.0, 2.0 if kind != "grasp_fails" else None,
                                     args)])
        assert err.value.hint is not None and "sim adapter supports all" in err.value.hint


def test_both_world_formats_are_read(tmp_path: Path) -> None:
    kin = tmp_path / "k.yaml"
    kin.write_text("start: {x: 1 m, z: 2 m}\nvehicle: {mass: 2.5 kg, thrust_gain: 0.2 m/s^2}\n"
                   "integration: {physics_step: 2 ms}\n", encoding="utf-8")
    a = KinematicAdapter(world=kin)
    assert a.world_model is None and a.config.vehicle_mass_kg == 2.5
    assert a.config.physics_step_s == pytest.approx(0.002)
    o = a.observe(0.0)
    assert (o["pose.x"], o["pose.z"]) == (1.0, 2.0) and o["camera.detections"] == ()
    s = KinematicAdapter(world=REPO / "missions" / "worlds" / "table_shelf.yaml", seed=3)
    assert s.world_model is not None and s.world_model.seed == 3
    assert len(s.world_model.packages) == 3
    bad = tmp_path / "bad.yaml"
    bad.write_text("vehicle: {mass: 0 kg}\n", encoding="utf-8")
    with pytest.raises(AdapterError, match="vehicle_mass_kg must be positive"):
        KinematicAdapter(world=bad)
    broken = _world(tmp_path, "start: {x: 0 m, z: 0 m}\n", "broken.yaml")  # no vehicle
    with pytest.raises(AdapterError, match="vehicle") as info:
        KinematicAdapter(world=broken)
    assert info.value.hint is not None and "validate" in info.value.hint
    assert KinematicConfig().vehicle_mass_kg == 3.2


def test_same_commands_and_seed_give_identical_observations() -> None:
    mission = _mission(REPO / "missions" / "sensor_place.yaml")
    world = _sim_world(mission)

    def record(seed: int) -> list[Any]:
        out: list[Any] = []
        run_mission(mission, KinematicAdapter(seed=seed, world=world, rate_hz=mission.rate_hz),
                    seed=seed, telemetry_hz=0.0, until_s=20.0,
                    on_tick=lambda t, state, s: out.append(
                        (t, state, s["pose.x"], s["pose.z"], s["pose.pitch"],
                         s["estimator.contact_force.x"], s["depth.points"][:3],
                         s["camera.detections"])))
        return out

    first = record(4)
    assert first == record(4)
    assert first != record(5)  # another seed draws another wall and other noise


PROBE = r"""
import importlib.abc, json, sys
from pathlib import Path
from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.sim import DEFAULT_WORLD
from missionlang.compiler import compile_file
from missionlang.runner import ScheduledEvent, run_mission

late = []
class Watch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        late.append(name)
        return None

path = Path(sys.argv[1])
mission = compile_file(path).mission
world = Path(mission.world) if mission.world and mission.adapter == "sim" else DEFAULT_WORLD
adapter = KinematicAdapter(seed=0, world=world, rate_hz=mission.rate_hz)
ticks = []
def on_tick(t, state, signals):
    if not ticks:
        sys.meta_path.insert(0, Watch())
    ticks.append(t)
script = [ScheduledEvent(5.0, "go")] if path.name == "preflight.yaml" else []
summary = run_mission(mission, adapter, events_script=script, until_s=400.0, on_tick=on_tick)
print(json.dumps({"late": sorted(set(late)), "ticks": len(ticks),
                  "outcome": summary.outcome.value}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.stem)
def test_no_module_is_imported_after_the_first_tick(path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True,
                          text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["ticks"] > 100
    assert report["late"] == [], f"imported inside a tick: {report['late']}"


def test_the_double_reports_the_ground_truth_as_the_sim_does() -> None:
    """task_truth(): what a campaign checks a reported success against, on the double too."""
    from missionlang.compiler import compile_file

    for name, world, key, after in (("pick_place", "table_shelf", "packages_on_slots", 3),
                                    ("sensor_place", "wall_sensor", "sensor_on_wall", True)):
        mission = compile_file(REPO / "missions" / f"{name}.yaml").mission
        assert mission is not None
        a = KinematicAdapter(world=REPO / "missions" / "worlds" / f"{world}.yaml",
                             rate_hz=mission.rate_hz)
        assert a.task_truth()[key] in (0, False)
        summary = run_mission(mission, a, telemetry_hz=0.0)
        assert summary.final_state == "done" and a.task_truth()[key] == after
