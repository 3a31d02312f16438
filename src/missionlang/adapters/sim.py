"""``sim``: the planar pymunk simulation as a platform adapter (issue 5).

Builds a pymunk space from a :class:`~missionlang.sim.world.World` (the default world is
``missions/worlds/table_shelf.yaml``): the ground, the table top, the shelf boards and the wall
as static shapes, each package as a dynamic box of its mass resting on the table. The
:class:`~missionlang.sim.vehicle.Vehicle` starts at the world's start pose; an
:class:`~missionlang.sim.camera.AnalyticCamera` mounted on its nose, looking forward and down,
reports the packages' and the slots' markers. ``observe(t)`` steps the physics at the vehicle's
fixed rate (1 kHz) up to ``t``, runs the thrust-gain and contact-force estimators on the IMU and,
in position mode, the adapter's own position loop (the paper's acceleration controller at the
mission rate), whose command the autopilot receives through its delay.

The vehicle carries an :class:`~missionlang.sim.arm_body.ArmBody` (the world's link lengths,
masses and mount; it starts folded when landed, stretched forward holding the payload with a
wall, else hanging straight down, held still) with a
:class:`~missionlang.sim.gripper.MagneticGripper` at its tip (the world's tolerance and attach
failure probability, seeded from the adapter seed); each package has a
:class:`~missionlang.sim.gripper.MatingPlate` on its top face. The gripper is updated after
every physics step.

Commands: ``rpyt`` (a mapping of roll_rad, pitch_rad, yaw_rate_rad_s, thrust_normalised, handed
to the autopilot as is) and ``position_setpoint`` ``[x, y, z]`` with ``yaw_setpoint`` (rad).
Until the first command the vehicle holds its start pose with the position loop. The arm:
``arm_joint_velocity`` ``[q1dot, q2dot]`` (rad/s), ``arm_cartesian`` ``[x, z]`` (an
end-effector target in the arm frame, driven by a
:class:`~missionlang.control.arm.CartesianArmController` at the mission rate), ``arm_power``
(bool); the gripper: ``gripper`` ``"release"``; ``motors`` (``"arm"``/``"disarm"``) and
``estimator`` (the thrust-gain mixing and a contact-force reset).

The vehicle stands on landing gear (a world start at ground level starts landed, disarmed,
arm folded) or starts in the air, trimmed. The wind's drag and injected pushes go through the
vehicle's ``external_force`` hook. With a wall in the world, the vehicle starts holding the
sensor payload, which an :class:`~missionlang.sim.adhesion.AdhesivePayload` sticks to the wall;
a depth sensor gives the wall's region of interest as ``depth.points``. Every fault kind of
:mod:`missionlang.faults` is injected (``schedule_faults``), and the world file's marker-loss
and frame-drop probabilities are drawn per camera frame. The physics is planar (x-z);
``pose.y`` stays 0, yaw is the autopilot's carried state and does not turn the camera.

Deterministic: fixed physics steps, seeded IMU and camera noise, gusts, drop-outs and
failure draws, no wall clock; the same world, seed, commands and faults give identical
observations. Imports the adapter interface, the simulation
modules, the control and estimation layers; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

import bisect
import math
import random
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pymunk

from missionlang.adapters.base import (
    INTERPRETER_SIGNALS,
    Adapter,
    AdapterError,
    CommandRejected,
    range_problem,
)
from missionlang.control.acceleration import (
    AccelerationController,
    TrackingReference,
    VehicleState,
)
from missionlang.control.arm import ArmConfig, CartesianArmController, PlanarArm
from missionlang.control.config import AccelerationControllerConfig
from missionlang.diagnostics import MissionError, suggestion_hint
from missionlang.estimation.contact_force import ContactForceEstimator
from missionlang.estimation.thrust_gain import ThrustGainEstimator
from missionlang.faults import FAULT_KINDS, Fault
from missionlang.loader import path_problem
from missionlang.resources import worlds_dir
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue
from missionlang.sim._body_access import space_stepper
from missionlang.sim.adhesion import AdhesionConfig, AdhesivePayload
from missionlang.sim.arm_body import ArmBody, ArmBodyConfig
from missionlang.sim.camera import (
    AnalyticCamera,
    Marker,
    PinholeIntrinsics,
    Rectangle,
    RenderedCamera,
    look_at,
)
from missionlang.sim.depth import DepthSensor, DepthSensorConfig
from missionlang.sim.gripper import GripperConfig, MagneticGripper, MatingPlate
from missionlang.sim.vehicle import SIGNAL_NAMES, Vehicle, VehicleConfig
from missionlang.sim.wind import WindConfig, WindModel
from missionlang.sim.world import World, load_world

__all__ = ["ARM_FOLDED_RAD", "ARM_FORWARD_RAD", "ARM_START_RAD", "CAMERA_MODES", "COMMANDS",
           "DEFAULT_WORLD", "GEAR_HEIGHT_M", "LANDED_HEIGHT_M", "SIM_CONTROLLER_CONFIG",
           "SimAdapter", "SimCameraConfig", "build_space"]

#: The paper's pick-and-place set-up, flown when no world file is given.
# The shipped worlds travel inside the package (missionlang.resources), so an installed
# missionlang finds its default world too.
DEFAULT_WORLD = worlds_dir() / "table_shelf.yaml"

COMMANDS: frozenset[str] = frozenset({
    "rpyt",  # {roll_rad, pitch_rad, yaw_rate_rad_s, thrust_normalised}: straight to autopilot
    "position_setpoint",  # [x, y, z] in m: the adapter's position loop; holds until replaced
    "yaw_setpoint",  # rad, for the position loop
    "arm_joint_velocity",  # [q1dot, q2dot] in rad/s: straight to the arm's motors
    "arm_cartesian",  # [x, z] in m, arm frame: the Cartesian arm controller; holds
    "arm_power",  # true / false: the arm's motors on or off
    "gripper",  # "release": flip the magnet's polarity
    "motors",  # "arm" / "disarm": the autopilot's motors
    "estimator",  # {thrust_gain: pickup|freeze|default, contact_force: reset}
})
CAMERA_MODES = ("analytic", "rendered")
#: The arm's start pose (mine): hanging straight down under the shoulder, held still by the
#: motors. Its centre of mass then sits under the vehicle's, so it puts no pitch torque on the
#: hover (a folded arm, whose links' mass sits to one side, biased the position loop by 9 cm).
ARM_START_RAD = (0.0, 0.0)
#: The arm folded for take-off and landing (mine): the upper link forward along the body, the
#: forearm folded back onto it (the elbow's limit), all of it above the landing gear's feet.
ARM_FOLDED_RAD = (math.pi / 2, -(math.pi - 0.05))
#: The arm stretched forward, level with its shoulder: how it holds the sensor payload.
ARM_FORWARD_RAD = (math.pi / 2, 0.0)
#: The landing gear (mine): feet this far below the body's centre, so a landed vehicle's
#: centre rests at LANDED_HEIGHT_M (the feet's radius added); a world start at or below it
#: starts on the ground.
GEAR_HEIGHT_M = 0.30
_GEAR_RADIUS_M = 0.01
LANDED_HEIGHT_M = GEAR_HEIGHT_M + _GEAR_RADIUS_M
_GEAR_TOP_HALF_SPAN_M = 0.20
_GEAR_FOOT_HALF_SPAN_M = 0.25
# The home pad's marker (mine): flat on the ground this far ahead of the start, where the
# nose camera of the landed vehicle looks (30 deg down from 26 cm up).
_PAD_AHEAD_M = 0.70
_PAD_MARKER_SIDE_M = 0.10
_PAD_THICKNESS_M = 0.002
_PAYLOAD_SIDE_M = 0.06  # the sensor payload's box (mine)
# The fastest the pad and a plate can close on each other (mine: the vehicle's 2.5 m/s, the arm's
# 0.7 rad/s over 55 cm and a falling package, with room to spare), and a margin: within this
# reach of a plate, the gripper is checked after every physics step.
_REACH_SPEED_M_S = 8.0
_REACH_MARGIN_M = 0.05
_MARKER_LOSS_S = 1.0  # a random marker loss (world file) lasts this long (mine)
_DEPTH_RATE_HZ = 5.0  # the depth sensor's frame rate (mine)
_DEPTH_MAX_POINTS = 200  # depth.points is thinned to at most this many (mine)
_ROI_WIDTH_M = 0.4  # the region of interest across the wall (along y; mine)
_WIND_SEED_SALT = 0x57494E44
_CAMERA_SEED_SALT = 0x43414D45
_RPYT_KEYS = ("roll_rad", "pitch_rad", "yaw_rate_rad_s", "thrust_normalised")

# Static geometry the World does not size (mine): a wide ground, shelf boards 2 cm thick,
# a wall 3 m tall and 20 cm thick, the table top 4 cm thick.
_GROUND_HALF_WIDTH_M = 50.0
_BOARD_THICKNESS_M = 0.02
_TABLE_TOP_THICKNESS_M = 0.04
_WALL_HEIGHT_M = 3.0
_WALL_THICKNESS_M = 0.2
_SURFACE_FRICTION = 0.8
_SLOT_LABEL_HEIGHT_M = 0.08  # a slot's marker: on a label plate this far above the board


@dataclass(frozen=True)
class SimCameraConfig:
    """The analytic camera on the vehicle (mine: a 640 x 480 camera with a 60 degree lens, on
    the nose and tilted down, so the table's packages and the shelf are in view from the
    default start pose)."""

    width_px: int = 640
    height_px: int = 480
    horizontal_fov_rad: float = math.radians(60.0)
    tilt_down_rad: float = math.radians(30.0)
    mount_forward_m: float = 0.25  # body x
    mount_up_m: float = -0.05  # body z
    package_marker_side_m: float = 0.05  # printed on each package's top face
    slot_marker_side_m: float = 0.10  # on a label plate above each shelf slot
    # Frames per second: detections are made at the mission ticks where a new frame is due
    # and held in between (the paper's tracker runs at camera rate, not at the control rate).
    rate_hz: float = 10.0


# The position loop's gains (mine). The paper's (Kp 2 / 1, Kd 5 / 7, |a_fb| <= 1 m/s^2,
# control/config.py) limit-cycle on this autopilot model: its pitch response (omega_n 4 rad/s,
# aa §6.9) and the 20 ms command delay leave no phase margin at their crossover. These came
# from a grid over Kp in 0.8-2.5 and Kd in 1.5-3 on a 0.5 m x 0.5 m step: settled to 5 cm in
# about 3 s, no sustained oscillation.
SIM_CONTROLLER_CONFIG = AccelerationControllerConfig(
    position_gain_xy_per_s2=0.8, position_gain_z_per_s2=0.8, velocity_gain_xy_per_s=1.5,
    velocity_gain_z_per_s=1.5, max_feedback_acc_m_s2=2.0)


def build_space(world: World
                ) -> tuple[pymunk.Space, list[pymunk.Body], pymunk.Shape | None]:
    """A pymunk space with the world's static surfaces and its packages (one dynamic box body
    each, in world order, resting on the table); gravity (0, -9.81) m/s^2. Also returns the
    wall's shape (None without a wall)."""
    space = pymunk.Space()
    space.gravity = (0.0, -9.81)
    # pymunk's default slop (0.1) is sized for pixels; in metres it lets boxes sink 10 cm and
    # the gripper's 2 mm contact window miss its plate (docs/sim_manipulation.md).
    space.collision_slop = 0.0005
    # Resting packages fall asleep (bit-identical poses, cheaper steps); the vehicle never
    # does, since the autopilot applies a force to it every step.
    space.sleep_time_threshold = 0.5
    static = space.static_body
    shapes: list[pymunk.Shape] = [
        pymunk.Segment(static, (-_GROUND_HALF_WIDTH_M, 0.0), (_GROUND_HALF_WIDTH_M, 0.0), 0.0)]
    if world.table is not None:
        t = world.table
        shapes.append(pymunk.Poly(static, [
            (t.left_m, t.height_m - _TABLE_TOP_THICKNESS_M), (t.right_m,
                                                              t.height_m - _TABLE_TOP_THICKNESS_M),
            (t.right_m, t.height_m), (t.left_m, t.height_m)]))
    if world.shelf is not None:
        boards: dict[float, tuple[float, float]] = {}
        for s in world.shelf.slots:
            lo, hi = boards.get(s.z_m, (math.inf, -math.inf))
            boards[s.z_m] = (min(lo, s.x_m - s.width_m / 2), max(hi, s.x_m + s.width_m / 2))
        for z, (lo, hi) in sorted(boards.items()):
            shapes.append(pymunk.Poly(static, [(lo, z - _BOARD_THICKNESS_M),
                                               (hi, z - _BOARD_THICKNESS_M), (hi, z), (lo, z)]))
    wall_shape: pymunk.Shape | None = None
    if world.wall is not None:
        x = world.wall.x_m
        # A solid slab behind the wall's face (a zero-width segment lets a fast body tunnel).
        wall_shape = pymunk.Poly(static, [(x, 0.0), (x + _WALL_THICKNESS_M, 0.0),
                                          (x + _WALL_THICKNESS_M, _WALL_HEIGHT_M),
                                          (x, _WALL_HEIGHT_M)])
        shapes.append(wall_shape)
    for shape in shapes:
        shape.friction = _SURFACE_FRICTION
    space.add(*shapes)
    bodies: list[pymunk.Body] = []
    base_z = world.table.height_m if world.table is not None else 0.0
    for p in world.packages:
        size = (p.length_m, p.height_m)
        body = pymunk.Body(p.mass_kg, pymunk.moment_for_box(p.mass_kg, size))
        body.position = (p.x_m, base_z + p.height_m / 2)
        box = pymunk.Poly.create_box(body, size)
        box.friction = _SURFACE_FRICTION
        space.add(body, box)
        bodies.append(body)
    return space, bodies, wall_shape


def _rotation(x_axis: Sequence[float], y_axis: Sequence[float], z_axis: Sequence[float]
              ) -> npt.NDArray[np.float64]:
    t = np.eye(4)
    t[:3, :3] = np.column_stack([x_axis, y_axis, z_axis])
    return t


# A package's top-face marker, read from the -x side: K's x to the viewer's right (world -y),
# y up the face (world +x), z out of the face (world +z).
_TOP_FACE = _rotation((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
# A slot's label facing -x: K's x world -y, y world +z, z world -x.
_FRONT_FACE = _rotation((0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0))


@dataclass(slots=True)
class _Rpyt:
    """A direct ``rpyt`` command, as the autopilot reads it."""

    roll_rad: float
    pitch_rad: float
    yaw_rate_rad_s: float
    thrust_normalised: float


def _planar(angle_rad: float) -> npt.NDArray[np.float64]:
    """The world rotation of a pymunk body turned by ``angle_rad`` (counter-clockwise in the
    x-z plane, i.e. about world -y)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


class SimAdapter(Adapter):
    name = "sim"
    summary = ("Planar pymunk physics: quadrotor with autopilot, battery, IMU, wind, camera "
               "and depth sensor, 2-DoF arm and magnetic gripper; table, packages, shelf, "
               "wall with an adhesive sensor payload; every fault kind.")
    fault_kinds = frozenset(FAULT_KINDS)

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = (), camera: SimCameraConfig | None = None,
                 vehicle_config: VehicleConfig | None = None,
                 camera_mode: str = "analytic", depth: DepthSensorConfig | None = None
                 ) -> None:
        super().__init__(seed=seed, world=world, rate_hz=rate_hz, events=events)
        if camera_mode not in CAMERA_MODES:
            raise AdapterError(f"sim: unknown camera mode {camera_mode!r}",
                               f"camera modes: {', '.join(CAMERA_MODES)}")
        self.camera_mode = camera_mode
        path = self.world if self.world is not None else DEFAULT_WORLD
        problem = path_problem(path)
        if problem is not None:
            said = f"no such world file: {path}" if problem.startswith("no such file") \
                else f"the world file: {problem}"
            raise AdapterError(f"sim: {said}",
                               "pass a world file with --world (see missions/worlds/)")
        try:
            self.world_model = load_world(path, self.seed)
        except MissionError as exc:
            raise AdapterError(f"sim: {exc}",
                               "run 'missionlang validate' on the world file") from None
        w = self.world_model
        self.space, self.package_bodies, self.wall_shape = build_space(w)
        # A start at or below the landing gear's height is on the ground: level, motors off.
        if vehicle_config is None:
            landed = w.start.z_m <= LANDED_HEIGHT_M
            vehicle_config = VehicleConfig(
                mass_kg=w.vehicle.mass_kg, moment_kg_m2=w.vehicle.inertia_kg_m2,
                start_position_m=(w.start.x_m, LANDED_HEIGHT_M if landed else w.start.z_m),
                start_pitch_rad=0.0 if landed else w.start.pitch_rad,
                armed_at_start=not landed)
        self.landed_at_start = vehicle_config.start_position_m[1] <= LANDED_HEIGHT_M + 1e-9
        noise_seed = self.seed % 2**32  # numpy's seed sequences take no negative numbers
        self.vehicle = Vehicle(vehicle_config, seed=noise_seed, space=self.space)
        self._add_landing_gear()
        arm_w = w.vehicle.arm
        holds_payload = w.wall is not None
        start_q = (ARM_FORWARD_RAD if holds_payload
                   else ARM_FOLDED_RAD if self.landed_at_start else ARM_START_RAD)
        self.arm = ArmBody(self.space, self.vehicle.body, ArmBodyConfig(
            link_lengths_m=arm_w.link_lengths_m, link_masses_kg=arm_w.link_masses_kg,
            mount_local_m=(arm_w.mount_x_m, arm_w.mount_z_m)),
            initial_joint_angles_rad=start_q)
        self._gripper_config = GripperConfig(
            tolerance_m=w.vehicle.gripper.tolerance_m,
            hold_moment_n_m=w.vehicle.gripper.hold_moment_n_m,
            attach_failure_probability=w.faults.attach_failure_probability)
        self.gripper = MagneticGripper(
            self.space, self.arm.end_effector_body, self.arm.end_effector_local_m,
            self._gripper_config, seed=noise_seed)
        for package, body in zip(w.packages, self.package_bodies, strict=True):
            self.gripper.add_plate(MatingPlate.on_top(body, package.height_m,
                                                      package.mating_plate.width_m))
        self.payload_body: pymunk.Body | None = None
        self.adhesive: AdhesivePayload | None = None
        if holds_payload:
            self._make_payload(noise_seed)
        bc = self.arm.config
        self.arm_controller = CartesianArmController(PlanarArm(ArmConfig(
            link_lengths_m=bc.link_lengths_m, joint_min_rad=bc.joint_min_rad,
            joint_max_rad=bc.joint_max_rad, max_joint_speed_rad_s=bc.max_joint_speed_rad_s)))
        self._arm_target: tuple[float, float] | None = None  # arm_cartesian's, in the arm frame
        self.camera_config = camera if camera is not None else SimCameraConfig()
        cc = self.camera_config
        intrinsics = PinholeIntrinsics.from_fov(cc.width_px, cc.height_px,
                                                cc.horizontal_fov_rad)
        self.camera: AnalyticCamera | RenderedCamera
        if camera_mode == "rendered":
            self.camera = RenderedCamera(intrinsics, seed=noise_seed)
        else:
            self.camera = AnalyticCamera(intrinsics, seed=noise_seed)
        self.depth_sensor = (DepthSensor(depth, seed=noise_seed)
                             if w.wall is not None else None)
        self._depth_frame = -1
        self._depth_points: tuple[dict[str, float], ...] = ()
        self.wind = WindModel(WindConfig(steady_m_s=(w.wind.x_m_s, w.wind.z_m_s),
                                         gust_std_m_s=w.wind.gust_std_m_s),
                              seed=noise_seed ^ _WIND_SEED_SALT)
        self._dt_s = self.vehicle.dt_s
        self._space_step = space_stepper(self.space)  # space.step, less pymunk's Python
        self._drag_linear = self.wind.linear_drag_kg_s  # (the wind's config is fixed)
        self._drag_quadratic = self.wind.half_rho_cda_kg_m
        # The air velocity of the current gust block, and the first physics step of the next
        # block (or of an injected gust's change, which sets it to 0): _air_force.
        self._air = (0.0, 0.0)
        self._air_next = 0
        self.vehicle.external_force = self._air_force
        self.controller = AccelerationController(SIM_CONTROLLER_CONFIG)
        self.thrust_gain = ThrustGainEstimator()
        self.contact_force = ContactForceEstimator()
        self._catalogue = SignalCatalogue(
            spec for name, spec in STANDARD_SIGNALS.items() if name not in INTERPRETER_SIGNALS)
        x, _, z = self.vehicle.position_m
        # position: the adapter's own loop holds _target; rpyt: the mission's commands go
        # straight to the autopilot; idle: on the ground, zero thrust until told otherwise.
        self._mode = "idle" if self.landed_at_start else "position"
        self._target: tuple[float, float, float] = (x, 0.0, z)
        self._yaw_target_rad = vehicle_config.start_yaw_rad
        self._sent: _Rpyt | None = None  # the last command sent to the autopilot
        self._sent_kt = self.thrust_gain.kt
        if self.landed_at_start:
            self._send(_Rpyt(0.0, 0.0, 0.0, 0.0))
        else:  # in the air: trimmed for the weight of the arm and what it holds
            self.vehicle.trim_pitch(self._gravity_torque_n_m())
        self._last: tuple[float, dict[str, Any]] | None = None
        self._closed = False
        self._slot_markers = self._make_slot_markers()
        self._package_markers: dict[int, tuple[tuple[float, float, float], Marker]] = {}
        self._frame = -1  # index of the last camera frame
        self._frame_t = 0.0  # its time
        self._detections: tuple[dict[str, Any], ...] = ()  # its records, mission frame
        # Faults: the schedule, the active ones, and the camera's own random drop-outs.
        self._faults: list[Fault] = []
        self._fault_starts: list[tuple[int, int]] = []  # (physics step, index), sorted
        self._fault_ends: list[tuple[int, int]] = []
        self._active: dict[int, Fault] = {}
        self._next_change = math.inf
        self._grasp_watch: int | None = None  # attempts count a one-shot grasp_fails awaits
        self._arm_power_wanted = True  # the mission's arm_power; a fault overrides it
        self._imu_good = self.vehicle.imu()
        self._camera_rng = random.Random(noise_seed ^ _CAMERA_SEED_SALT)
        self._lost_until: dict[int, float] = {}  # marker id -> end of a random loss
        p = w.faults.marker_loss_probability
        self._loss_per_frame = 1.0 - (1.0 - p) ** (1.0 / cc.rate_hz) if p < 1.0 else 1.0
        self._frames_dropped = 0
        self._marker_dropouts = 0
        self._external_n = (0.0, 0.0)
        self._last_estimate: npt.NDArray[np.float64] = np.zeros(3)

    def _gravity_torque_n_m(self) -> float:
        """The torque of the arm's links and of what the gripper holds, by their weight about
        the vehicle's centre (pymunk's sign: counter-clockwise positive)."""
        x_body = self.vehicle.body.position.x
        held = self.gripper.attached_body
        bodies = [self.arm.link1, self.arm.link2, *([held] if held is not None else [])]
        g = -self.space.gravity.y
        return sum(-b.mass * g * (b.position.x - x_body) for b in bodies)

    def _add_landing_gear(self) -> None:
        """Two skid legs under the body (mine: feet 30 cm below its centre, 25 cm either
        side), so the vehicle can stand on the ground with its arm folded above it. They
        carry no mass of their own (the body's mass is the world file's)."""
        body = self.vehicle.body
        half_h = self.vehicle.config.size_m[1] / 2
        legs = []
        for side in (-1.0, 1.0):
            leg = pymunk.Segment(body, (side * _GEAR_TOP_HALF_SPAN_M, -half_h),
                                 (side * _GEAR_FOOT_HALF_SPAN_M, -GEAR_HEIGHT_M),
                                 _GEAR_RADIUS_M)
            leg.friction = _SURFACE_FRICTION
            leg.filter = self.vehicle.shape.filter
            legs.append(leg)
        self.space.add(*legs)
        self.landing_gear = tuple(legs)

    def _make_payload(self, seed: int) -> None:
        """The adhesive sensor payload, held by the magnet at the end of the stretched arm,
        its adhesive face towards the wall (+x)."""
        wall = self.world_model.wall
        assert wall is not None and self.wall_shape is not None
        side = _PAYLOAD_SIDE_M
        mass = wall.payload.mass_kg
        body = pymunk.Body(mass, pymunk.moment_for_box(mass, (side, side)))
        tip = self.arm.end_effector_body.local_to_world(self.arm.end_effector_local_m)
        offset = self.gripper.config.pad_radius_m + side / 2
        body.position = (tip.x + offset, tip.y)
        body.velocity = self.vehicle.body.velocity
        shape = pymunk.Poly.create_box(body, (side, side))
        shape.friction = _SURFACE_FRICTION
        self.space.add(body, shape)
        self.payload_body = body
        plate = MatingPlate(body, (-side / 2, 0.0), side, (-1.0, 0.0))
        self.gripper.add_plate(plate)
        # The sensor starts in the magnet's hold (as the original's sensor-place task does).
        self.gripper.hold(plate)
        self.adhesive = AdhesivePayload(
            self.space, shape, self.wall_shape,
            AdhesionConfig(force_threshold_n=wall.payload.force_threshold_n,
                           dwell_time_s=wall.payload.dwell_time_s,
                           hold_force_n=wall.payload.hold_force_n,
                           failure_probability=wall.payload.failure_probability),
            seed=seed)

    # ------------------------------------------------------------------ interface
    def signals(self) -> SignalCatalogue:
        return self._catalogue

    def capabilities(self) -> frozenset[str]:
        return COMMANDS

    def observe(self, t: float) -> Mapping[str, Any]:
        repeated = self._repeat_or_check(self._last, t)
        if repeated is not None:
            return repeated
        self._step_to(t)
        kt, estimate = self._estimate(t)
        if self._mode == "position":
            self._send(self._position_loop(t))
        if self._arm_target is not None:
            self._arm_loop(t)
        values = self._values(t, kt, estimate)
        self._last = (t, values)
        return dict(values)

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        problems: list[str] = []
        replan = arm_replan = False
        for key, value in commands.items():
            problem = self._apply(key, value)
            if problem:
                problems.append(problem)
            elif key in ("position_setpoint", "yaw_setpoint"):
                replan = True
            elif key == "arm_cartesian":
                arm_replan = True
        if replan and self._mode == "position" and self._last is not None:
            self._send(self._position_loop(t))  # the new setpoint acts from this tick on
        if arm_replan and self._arm_target is not None:
            self._arm_loop(t)  # the new arm target acts from this tick on
        if problems:
            raise CommandRejected(problems)

    def schedule_faults(self, faults: Sequence[Fault]) -> None:
        """Take faults to inject (each checked; see missionlang.faults and docs/faults.md).
        A fault starts with the first physics step at or after its ``at`` and ends with the
        first at or after its ``until``; one already past is refused."""
        self._check_faults(faults)
        now = self.vehicle.step_index
        for fault in faults:
            start = self._step_of(fault.at_s)
            if start < now:
                raise AdapterError(f"sim: the fault '{fault.kind}' at {fault.at_s:g} s is in "
                                   f"the past (the simulation is at {self.vehicle.time_s:g} s)")
            index = len(self._faults)
            self._faults.append(fault)
            bisect.insort(self._fault_starts, (start, index))
            if fault.until_s is not None:
                bisect.insort(self._fault_ends, (self._step_of(fault.until_s), index))
        self._next_change = self._next_fault_step()

    def chance_faults(self) -> Mapping[str, int]:
        """The world's chance faults of this run: attach attempts and the failed ones, adhesion
        attempts and failures, camera frames dropped, marker drop-outs started."""
        counts = {"attach_attempts": self.gripper.attach_attempts,
                  "attach_failures": self.gripper.attach_failures,
                  "frames_dropped": self._frames_dropped,
                  "marker_dropouts": self._marker_dropouts}
        if self.adhesive is not None:
            counts["adhesion_attempts"] = self.adhesive.attempts
            counts["adhesion_failures"] = self.adhesive.failures
        return counts

    def task_truth(self) -> Mapping[str, Any]:
        """The world's ground truth of the task now (docs/campaigns.md): each package is on
        its slot when it rests on the board of the slot its destination names (its bottom
        within 2 cm of the board, its centre within the slot's width, upright within 10 deg,
        still, and not in the gripper); the sensor payload is on the wall when it is stuck
        there and out of the gripper. Keys: ``packages``, ``packages_on_slots`` (with a
        package world), ``sensor_on_wall`` (with a wall)."""
        truth: dict[str, Any] = {}
        w = self.world_model
        if w.packages and w.shelf is not None:
            slots = {slot.marker_id: slot for slot in w.shelf.slots}
            held = self.gripper.attached_body
            placed = 0
            for package, body in zip(w.packages, self.package_bodies, strict=True):
                slot = slots[package.destination]
                bottom = body.position.y - package.height_m / 2
                if (body is not held and abs(bottom - slot.z_m) <= 0.02
                        and abs(body.position.x - slot.x_m) <= slot.width_m / 2
                        and abs(math.remainder(body.angle, 2 * math.pi)) <= math.radians(10)
                        and body.velocity.length < 0.05):
                    placed += 1
            truth["packages"], truth["packages_on_slots"] = len(w.packages), placed
        if self.adhesive is not None:
            truth["sensor_on_wall"] = bool(self.adhesive.stuck and not self.gripper.attached)
        return truth

    def close(self) -> None:
        self._closed = True

    # ------------------------------------------------------------------ model
    def _step_of(self, t: float) -> int:
        return math.ceil(t / self.vehicle.dt_s - 1e-9)

    def _step_to(self, t: float) -> None:
        """Step the physics to the last 1 kHz step at or before ``t``: fault changes due at
        a step, the vehicle's hooks around each ``space.step`` (its ``external_force`` hook
        adds the wind's drag and any pushed force, :meth:`_air_force`), the gripper's and the
        adhesive's updates after it."""
        v = self.vehicle
        target = math.floor(t / v.dt_s + 1e-9)
        step, dt = self._space_step, v.dt_s
        before, after = v.before_physics_step, v.after_physics_step
        gripper, adhesive = self.gripper, self.adhesive
        # The gripper's check after every step, only where the pad could reach a plate before
        # the next tick (it is far from every plate nearly all the time; see _gripper_near).
        steps = target - v.step_index
        update = gripper.update if self._gripper_near(steps) else None
        if update is None and steps > 0:
            gripper.idle(steps * dt)  # far from every plate for these steps
        for k in range(v.step_index, target):
            if k >= self._next_change:
                self._fault_changes(k)
            before()
            step(dt)
            after()
            if update is not None:
                update()
            if adhesive is not None:
                adhesive.update()
            if self._grasp_watch is not None and gripper.attach_attempts != self._grasp_watch:
                self._grasp_watch = None  # the one attempt it was to spoil is made
                gripper.config = self._gripper_config

    def _gripper_near(self, steps: int) -> bool:
        """Whether the pad could touch a mating plate within the next ``steps`` physics steps:
        attached, or within ``_REACH_SPEED_M_S`` times that time (plus the plate's half width,
        the pad and a margin) of a plate's centre. Farther, every check of those steps would
        find the switch open, which it already is (the last check, at this same moment, was
        just as far), so skipping them changes nothing."""
        g = self.gripper
        if g.attached or g.switch_pressed:
            return True
        tip_x, tip_z = g.tip_world_m()
        travel = _REACH_SPEED_M_S * steps * self.vehicle.dt_s + _REACH_MARGIN_M \
            + g.config.pad_radius_m
        for plate in g.plates:
            c = plate.body.local_to_world(plate.center_local_m)
            reach = travel + plate.width_m / 2
            if (c.x - tip_x) ** 2 + (c.y - tip_z) ** 2 <= reach * reach:
                return True
        return False

    def _air_force(self, k: int, vx: float, vz: float) -> tuple[float, float]:
        """The vehicle's ``external_force`` hook for physics step ``k``: the wind's drag at
        the body's velocity, plus the ``external_force`` faults' push (N, world x and z)."""
        # WindModel.drag_at, written out here: it runs every physics step, and the air velocity
        # changes only once per gust block (10 steps), so it is taken from the wind only then.
        if k >= self._air_next:
            self._refresh_air(k)
        ax, az = self._air
        rx, rz = ax - vx, az - vz
        c = self._drag_linear + self._drag_quadratic * math.sqrt(rx * rx + rz * rz)
        ex, ez = self._external_n
        return c * rx + ex, c * rz + ez

    def _refresh_air(self, k: int) -> None:
        """The air velocity from physics step ``k`` on, and the step where it next changes:
        the first one in a later gust block (the block of step j is WindModel.block_of(j dt))."""
        dt, wind = self._dt_s, self.wind
        self._air = wind.air_velocity_m_s(k * dt)
        block = wind.block_of(k * dt)
        nxt = k + 1
        while wind.block_of(nxt * dt) == block:
            nxt += 1
        self._air_next = nxt

    def _next_fault_step(self) -> float:
        candidates = [float(step) for step, index in self._fault_starts[:1]]
        candidates += [float(step) for step, index in self._fault_ends[:1]]
        return min(candidates, default=math.inf)

    def _fault_changes(self, k: int) -> None:
        """Start and end the faults due at physics step ``k``."""
        while self._fault_ends and self._fault_ends[0][0] <= k:
            _, index = self._fault_ends.pop(0)
            if index in self._active:
                self._end_fault(self._active.pop(index))
        while self._fault_starts and self._fault_starts[0][0] <= k:
            _, index = self._fault_starts.pop(0)
            fault = self._faults[index]
            if FAULT_KINDS[fault.kind].window != "none":  # a one-shot is done at its start
                self._active[index] = fault
            self._start_fault(fault)
        self._next_change = self._next_fault_step()
        self._refresh_fault_levels()

    def _start_fault(self, fault: Fault) -> None:
        kind = fault.kind
        if kind == "battery_drop":
            self.vehicle.set_battery_percent(fault.arg("percent"))
        elif kind == "pilot_takeover":
            self.vehicle.set_sdk_mode(False)
        elif kind == "grip_lost":
            self.gripper.drop()
        elif kind == "arm_power_off":
            self.arm.set_power(False)
        elif kind == "grasp_fails":
            self.gripper.config = replace(self._gripper_config, attach_failure_probability=1.0)
            if fault.until_s is None:
                self._grasp_watch = self.gripper.attach_attempts

    def _end_fault(self, fault: Fault) -> None:
        kind = fault.kind
        if kind == "pilot_takeover" and not self._any_active("pilot_takeover"):
            self.vehicle.set_sdk_mode(True)
        elif kind == "arm_power_off" and not self._any_active("arm_power_off"):
            self.arm.set_power(self._arm_power_wanted)
        elif kind == "grasp_fails" and not self._any_active("grasp_fails"):
            self._grasp_watch = None
            self.gripper.config = self._gripper_config

    def _any_active(self, kind: str) -> bool:
        return any(f.kind == kind for f in self._active.values())

    def _refresh_fault_levels(self) -> None:
        """The summed levels of the active forces and gusts (recomputed, never accumulated,
        so a fault's end restores exactly the value before it)."""
        forces = [f for f in self._active.values() if f.kind == "external_force"]
        self._external_n = (sum(f.arg("x") for f in forces), sum(f.arg("z") for f in forces))
        gusts = [f for f in self._active.values() if f.kind == "wind_gust"]
        self.wind.extra_m_s = (sum(f.arg("x") for f in gusts), sum(f.arg("z") for f in gusts))
        self._air_next = 0  # the air velocity again at the next step

    def _imu(self) -> tuple[Any, bool]:
        """The IMU sample now and whether it is valid (an imu_nan fault: the last good one,
        and False)."""
        if self._any_active("imu_nan"):
            return self._imu_good, False
        self._imu_good = self.vehicle.imu()
        return self._imu_good, True

    def _arm_loop(self, t: float) -> None:
        """The Cartesian arm controller at the mission rate, towards ``arm_cartesian``."""
        assert self._arm_target is not None
        cmd = self.arm_controller.update(t, self.arm.joint_angles_rad(), self._arm_target)
        self.arm.set_joint_velocity(cmd.joint_velocity_rad_s)

    def _position_loop(self, t: float) -> _Rpyt:
        v = self.vehicle
        imu, _ = self._imu()
        state = VehicleState(v.position_m, v.velocity_m_s, imu.yaw_rad, imu.roll_rad,
                             imu.pitch_rad, imu.angular_velocity_rad_s, self.thrust_gain.kt)
        cmd = self.controller.update(t, state, TrackingReference(
            self._target, yaw_rad=self._yaw_target_rad))
        return _Rpyt(cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rate_rad_s, cmd.thrust_normalised)

    def _send(self, cmd: _Rpyt) -> None:
        """Hand ``cmd`` to the autopilot (it acts after the autopilot's delay); a second call
        in one tick replaces the first."""
        self.vehicle.command(cmd)
        self._sent = cmd
        self._sent_kt = self.thrust_gain.kt

    def _estimate(self, t: float) -> tuple[float, npt.NDArray[np.float64]]:
        """Fold the IMU at ``t`` into both estimators, paired with the command in force since
        the last tick (the estimators' one-tick delay; the autopilot's is 20 ms)."""
        if self._sent is not None and self._last is not None:
            last_t = self._last[0]
            self.thrust_gain.record_command(last_t, self._sent.thrust_normalised)
            self.contact_force.record_command(last_t,
                                              self._sent_kt * self._sent.thrust_normalised)
        imu, valid = self._imu()
        if not valid:  # the estimators hold through an IMU fault
            return self.thrust_gain.kt, self._last_estimate
        kt = self.thrust_gain.update(t, imu.roll_rad, imu.pitch_rad, imu.body_accel_m_s2)
        estimate = self.contact_force.update(t, imu.roll_rad, imu.pitch_rad, imu.yaw_rad,
                                             imu.body_accel_m_s2)
        self._last_estimate = estimate
        return kt, estimate

    def marker_list(self) -> list[Marker]:
        """The world's markers now: each package's on its top face (following the package
        body), each slot's on a label plate above the board, facing -x."""
        side = self.camera_config.package_marker_side_m
        out: list[Marker] = []
        pairs = zip(self.world_model.packages, self.package_bodies, strict=True)
        for i, (package, body) in enumerate(pairs):
            key = (body.position.x, body.position.y, body.angle)
            cached = self._package_markers.get(i)
            if cached is None or cached[0] != key:
                pose = _TOP_FACE.copy()
                pose[:3, :3] = _planar(body.angle) @ pose[:3, :3]
                top = body.local_to_world((0.0, package.height_m / 2))
                pose[:3, 3] = (top.x, 0.0, top.y)
                cached = (key, Marker(package.marker_id, side, pose))
                self._package_markers[i] = cached
            out.append(cached[1])
        return out + self._slot_markers

    def _make_slot_markers(self) -> list[Marker]:
        """The markers that never move: each shelf slot's label, and the home pad's."""
        out = []
        start = self.world_model.start
        if start.pad_marker_id is not None:
            pose = _TOP_FACE.copy()
            pose[:3, 3] = (start.x_m + _PAD_AHEAD_M, 0.0, _PAD_THICKNESS_M)
            out.append(Marker(start.pad_marker_id, _PAD_MARKER_SIDE_M, pose))
        if self.world_model.shelf is None:
            return out
        for slot in self.world_model.shelf.slots:
            pose = _FRONT_FACE.copy()
            pose[:3, 3] = (slot.x_m, 0.0, slot.z_m + _SLOT_LABEL_HEIGHT_M)
            out.append(Marker(slot.marker_id, self.camera_config.slot_marker_side_m, pose))
        return out

    def camera_pose(self) -> npt.NDArray[np.float64]:
        """``T_W_C`` of the nose camera: forward along the body x, tilted down."""
        cc = self.camera_config
        pitch = -self.vehicle.body.angle
        eye = self.vehicle.body.local_to_world((cc.mount_forward_m, cc.mount_up_m))
        down = pitch + cc.tilt_down_rad
        return _planar_look(eye.x, eye.y, down)

    def detections(self, t: float, pose: npt.NDArray[np.float64] | None = None) -> list[Any]:
        """The camera's marker detections at ``t`` (sorted by id), from ``pose`` (``T_W_C``;
        default: the camera's pose now)."""
        if pose is None:
            pose = self.camera_pose()
        return self.camera.detect(t, self.marker_list(), pose)

    def _camera_frame(self, t: float) -> tuple[dict[str, Any], ...]:
        """The detections of the camera frame due at ``t``, or of the last one (as records in
        the mission frame, the ``camera.detections`` signal; their ``age`` is set by the
        caller). A dropped frame (the world's frame_drop_probability, or a frame_drop fault)
        leaves the last frame's; a lost marker (the world's marker_loss_probability, for
        1 s, or a marker_lost fault) is left out."""
        frame = math.floor(t * self.camera_config.rate_hz + 1e-9)
        if frame == self._frame:
            return self._detections
        self._frame = frame
        # The draws come in a fixed order every frame (drop, then one per detection by id),
        # so a seed gives the same drop-outs whatever the mission does with them.
        rng = self._camera_rng
        dropped = rng.random() < self.world_model.faults.frame_drop_probability
        self._frames_dropped += dropped
        if dropped or self._any_active("frame_drop"):
            return self._detections
        self._frame_t = t
        lost_all = False
        lost: set[int] = set()
        for f in self._active.values():
            if f.kind == "marker_lost":
                if "marker" in f.args:
                    lost.add(int(f.args["marker"]))
                else:
                    lost_all = True
        pose = self.camera_pose()
        records = []
        for d in self.detections(t, pose):
            until = self._lost_until.get(d.marker_id)
            if until is None or t >= until:
                if rng.random() < self._loss_per_frame:
                    self._lost_until[d.marker_id] = until = t + _MARKER_LOSS_S
                    self._marker_dropouts += 1
            if lost_all or d.marker_id in lost or (until is not None and t < until):
                continue
            t_w_k = pose @ d.transform_c_k
            records.append({
                "id": d.marker_id, "x": float(t_w_k[0, 3]), "y": float(t_w_k[1, 3]),
                "z": float(t_w_k[2, 3]),
                # The markers' x axis is world -y when they are square to the plane;
                # yaw is its heading from there (0 for every marker of a level world).
                "yaw": _wrap(math.atan2(float(t_w_k[1, 0]), float(t_w_k[0, 0]))
                             + math.pi / 2),
                "distance": d.distance_m, "age": 0.0})
        self._detections = tuple(records)
        return self._detections

    def depth_pose(self) -> npt.NDArray[np.float64]:
        """``T_W_D`` of the depth sensor: beside the nose camera, looking along the body x."""
        cc = self.camera_config
        pitch = -self.vehicle.body.angle
        eye = self.vehicle.body.local_to_world((cc.mount_forward_m, cc.mount_up_m))
        return _planar_look(eye.x, eye.y, pitch)

    def roi_rectangle(self) -> Rectangle | None:
        """The wall's region of interest as a rectangle facing -x (None without a wall)."""
        wall = self.world_model.wall
        if wall is None:
            return None
        pose = _FRONT_FACE.copy()
        pose[:3, 3] = (wall.x_m, 0.0, (wall.roi.z_min_m + wall.roi.z_max_m) / 2)
        return Rectangle(pose, _ROI_WIDTH_M, wall.roi.z_max_m - wall.roi.z_min_m)

    def _depth_frame_points(self, t: float) -> tuple[dict[str, float], ...]:
        """``depth.points``: the depth sensor's frame due at ``t`` (5 Hz), or the last one;
        at most 200 points, evenly thinned, in the mission frame."""
        if self.depth_sensor is None:
            return ()
        frame = math.floor(t * _DEPTH_RATE_HZ + 1e-9)
        if frame == self._depth_frame:
            return self._depth_points
        self._depth_frame = frame
        roi = self.roi_rectangle()
        assert roi is not None
        pose = self.depth_pose()
        points_c = self.depth_sensor.measure(t, roi, pose)  # drawn even when lost: the
        if self._any_active("depth_lost"):                   # noise stream stays in step
            self._depth_points = ()
            return self._depth_points
        if len(points_c) > _DEPTH_MAX_POINTS:
            stride = math.ceil(len(points_c) / _DEPTH_MAX_POINTS)
            points_c = points_c[::stride]
        points_w = points_c @ pose[:3, :3].T + pose[:3, 3]
        self._depth_points = tuple({"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}
                                   for p in points_w)
        return self._depth_points

    def _values(self, t: float, kt: float, estimate: npt.NDArray[np.float64]
                ) -> dict[str, Any]:
        values: dict[str, Any] = dict(self.vehicle.signals())
        assert set(values) == set(SIGNAL_NAMES)
        if self._any_active("imu_nan"):
            values.update({"pose.roll": math.nan, "pose.pitch": math.nan,
                           "pose.yaw": math.nan})
        mass = self.vehicle.config.mass_kg
        # The world is planar: what holds the vehicle in y is the plane itself, which eq. 15
        # would read as a contact force (any roll tilts the thrust out of the plane). There
        # is no y to push or be pushed along, so none is reported.
        fx, fz = float(estimate[0]) * mass, float(estimate[2]) * mass
        fy = 0.0
        x, _, z = self.vehicle.position_m
        tracking = (math.hypot(self._target[0] - x, self._target[2] - z)
                    if self._mode == "position" else 0.0)
        q1, q2 = (float(q) for q in self.arm.joint_angles_rad())
        detections = self._camera_frame(t)
        if detections and t != self._frame_t:
            age = t - self._frame_t
            detections = tuple({**d, "age": age} for d in detections)
        values.update({
            "arm.powered": self.arm.powered,
            "arm.joint1": q1, "arm.joint2": q2,
            "gripper.engaged": self.gripper.switch_pressed,
            "camera.markers_visible": len(detections),
            "camera.detections": detections,
            "depth.points": self._depth_frame_points(t),
            "estimator.thrust_gain": kt,
            "estimator.contact_force.x": fx,
            "estimator.contact_force.y": fy,
            "estimator.contact_force.z": fz,
            "estimator.contact_force": math.sqrt(fx * fx + fy * fy + fz * fz),
            "estimator.external_acceleration.x": fx / mass,
            "estimator.external_acceleration.y": fy / mass,
            "estimator.external_acceleration.z": fz / mass,
            "tracking.error": tracking,
        })
        return values

    # ------------------------------------------------------------------ commands
    def _estimator_command(self, value: Any) -> str | None:
        """The ``estimator`` command (the mission's ``estimator`` action): the thrust-gain
        estimator's mixing gain set for a pick-up, frozen for contact, or back to its
        default; the contact-force estimate reset."""
        if not isinstance(value, Mapping) or not value or \
                not set(value) <= {"thrust_gain", "contact_force"}:
            return ("estimator must be a mapping of thrust_gain and/or contact_force, got "
                    f"{value!r}")
        mode = value.get("thrust_gain")
        if mode is not None and mode not in _THRUST_GAIN_MODES:
            return f"estimator thrust_gain must be pickup, freeze or default, got {mode!r}"
        if value.get("contact_force", "reset") != "reset":
            return f"estimator contact_force must be reset, got {value['contact_force']!r}"
        if mode == "pickup":
            self.thrust_gain.use_pickup_mixing_gain()
        elif mode == "freeze":
            self.thrust_gain.freeze()
        elif mode == "default":
            self.thrust_gain.reset_mixing_gain()
        if "contact_force" in value:
            self.contact_force.reset()
            self._last_estimate = np.zeros(3)
        return None

    def _apply(self, key: str, value: Any) -> str | None:
        out_of_range = range_problem(key, value)
        if out_of_range is not None:
            return out_of_range
        if key == "position_setpoint":
            vec = _vector(value, 3)
            if vec is None:
                return f"position_setpoint must be [x, y, z] in m, got {value!r}"
            self._mode, self._target = "position", (vec[0], 0.0, vec[2])
        elif key == "yaw_setpoint":
            if not _finite(value):
                return f"yaw_setpoint must be a number in rad, got {value!r}"
            self._yaw_target_rad = float(value)
        elif key == "rpyt":
            if not isinstance(value, Mapping) or set(value) != set(_RPYT_KEYS) \
                    or not all(_finite(value[k]) for k in _RPYT_KEYS):
                return ("rpyt must be a mapping of finite numbers with the keys "
                        + ", ".join(_RPYT_KEYS) + f", got {value!r}")
            self._mode = "rpyt"
            self._send(_Rpyt(*(float(value[k]) for k in _RPYT_KEYS)))
        elif key == "arm_joint_velocity":
            qdot = _vector(value, 2)
            if qdot is None:
                return f"arm_joint_velocity must be [q1dot, q2dot] in rad/s, got {value!r}"
            self._arm_target = None
            self.arm.set_joint_velocity(qdot)
        elif key == "arm_cartesian":
            xz = _vector(value, 2)
            if xz is None:
                return f"arm_cartesian must be [x, z] in m (arm frame), got {value!r}"
            self._arm_target = (xz[0], xz[1])
        elif key == "arm_power":
            if not isinstance(value, bool):
                return f"arm_power must be true or false, got {value!r}"
            self._arm_power_wanted = value
            if not self._any_active("arm_power_off"):
                self.arm.set_power(value)
        elif key == "estimator":
            problem = self._estimator_command(value)
            if problem:
                return problem
        elif key == "motors":
            if value == "arm":
                self.vehicle.arm()
            elif value == "disarm":
                self.vehicle.disarm()
            else:
                return f"motors must be \"arm\" or \"disarm\", got {value!r}"
        elif key == "gripper":
            if value != "release":
                return f"gripper must be \"release\", got {value!r}"
            self.gripper.release()
        else:
            return (f"the sim adapter has no command '{key}'; "
                    + suggestion_hint(key, COMMANDS, "commands"))
        return None


_THRUST_GAIN_MODES = ("pickup", "freeze", "default")


def _planar_look(x: float, z: float, down_rad: float) -> npt.NDArray[np.float64]:
    """``T_W_C`` of a camera at (x, 0, z) looking along the x-z plane, ``down_rad`` below the
    horizontal (+x); its up is the perpendicular in that plane, so any attitude is valid (a
    vehicle on its back included)."""
    e = np.array([x, 0.0, z])
    forward = np.array([math.cos(down_rad), 0.0, -math.sin(down_rad)])
    up = np.array([math.sin(down_rad), 0.0, math.cos(down_rad)])
    return look_at(e, e + forward, up)


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def _vector(value: Any, n: int) -> list[float] | None:
    if hasattr(value, "tolist"):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != n \
            or not all(_finite(v) for v in value):
        return None
    return [float(v) for v in value]
