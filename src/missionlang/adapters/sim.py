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
masses and mount; it starts hanging straight down, held still) with a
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
(bool); the gripper: ``gripper`` ``"release"``.

Not simulated yet: the adhesive payload, wind, and the world file's fault probabilities other
than the attach failure. The physics is planar (x-z); ``pose.y`` stays 0, yaw is the
autopilot's carried state and does not turn the camera. A bent arm's weight off the vehicle's
centre pitches it; the autopilot and the position loop have no integral action, so the vehicle
then drifts (tens of cm) while the arm is bent.

Deterministic: fixed physics steps, seeded IMU and camera noise and attach-failure draws,
no wall clock; the same world,
seed and commands give identical observations. Imports the adapter interface, the simulation
modules, the control and estimation layers; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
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
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue
from missionlang.sim.arm_body import ArmBody, ArmBodyConfig
from missionlang.sim.camera import (
    AnalyticCamera,
    Marker,
    PinholeIntrinsics,
    look_at,
)
from missionlang.sim.gripper import GripperConfig, MagneticGripper, MatingPlate
from missionlang.sim.vehicle import SIGNAL_NAMES, Vehicle, VehicleConfig
from missionlang.sim.world import World, load_world

__all__ = ["ARM_START_RAD", "COMMANDS", "DEFAULT_WORLD", "SIM_CONTROLLER_CONFIG", "SimAdapter",
           "SimCameraConfig", "build_space"]

#: The paper's pick-and-place set-up, flown when no world file is given.
# The shipped worlds travel inside the package (src/missionlang/worlds is a link to
# missions/worlds, as schemas/ is), so an installed missionlang finds its default world too.
DEFAULT_WORLD = Path(str(resources.files("missionlang").joinpath("worlds").joinpath(
    "table_shelf.yaml")))

COMMANDS: frozenset[str] = frozenset({
    "rpyt",  # {roll_rad, pitch_rad, yaw_rate_rad_s, thrust_normalised}: straight to autopilot
    "position_setpoint",  # [x, y, z] in m: the adapter's position loop; holds until replaced
    "yaw_setpoint",  # rad, for the position loop
    "arm_joint_velocity",  # [q1dot, q2dot] in rad/s: straight to the arm's motors
    "arm_cartesian",  # [x, z] in m, arm frame: the Cartesian arm controller; holds
    "arm_power",  # true / false: the arm's motors on or off
    "gripper",  # "release": flip the magnet's polarity
})
#: The arm's start pose (mine): hanging straight down under the shoulder, held still by the
#: motors. Its centre of mass then sits under the vehicle's, so it puts no pitch torque on the
#: hover (a folded arm, whose links' mass sits to one side, biased the position loop by 9 cm).
ARM_START_RAD = (0.0, 0.0)
_RPYT_KEYS = ("roll_rad", "pitch_rad", "yaw_rate_rad_s", "thrust_normalised")

# Static geometry the World does not size (mine): a wide ground, shelf boards 2 cm thick,
# a wall 3 m tall, the table top 4 cm thick.
_GROUND_HALF_WIDTH_M = 50.0
_BOARD_THICKNESS_M = 0.02
_TABLE_TOP_THICKNESS_M = 0.04
_WALL_HEIGHT_M = 3.0
_SURFACE_FRICTION = 0.8
_CANDIDATE_MARGIN_RAD = math.radians(10.0)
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


def build_space(world: World) -> tuple[pymunk.Space, list[pymunk.Body]]:
    """A pymunk space with the world's static surfaces and its packages (one dynamic box body
    each, in world order, resting on the table); gravity (0, -9.81) m/s^2."""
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
    if world.wall is not None:
        x = world.wall.x_m
        shapes.append(pymunk.Segment(static, (x, 0.0), (x, _WALL_HEIGHT_M), 0.0))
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
    return space, bodies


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
    summary = ("Planar pymunk physics: quadrotor with autopilot, battery, IMU and analytic "
               "camera, 2-DoF arm and magnetic gripper; table, packages, shelf.")

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = (), camera: SimCameraConfig | None = None,
                 vehicle_config: VehicleConfig | None = None) -> None:
        super().__init__(seed=seed, world=world, rate_hz=rate_hz, events=events)
        path = self.world if self.world is not None else DEFAULT_WORLD
        if not path.is_file():
            raise AdapterError(f"sim: no such world file: {path}",
                               "pass a world file with --world (see missions/worlds/)")
        try:
            self.world_model = load_world(path, self.seed)
        except MissionError as exc:
            raise AdapterError(f"sim: {exc}",
                               "run 'missionlang validate' on the world file") from None
        w = self.world_model
        self.space, self.package_bodies = build_space(w)
        if vehicle_config is None:
            vehicle_config = VehicleConfig(
                mass_kg=w.vehicle.mass_kg, moment_kg_m2=w.vehicle.inertia_kg_m2,
                start_position_m=(w.start.x_m, w.start.z_m), start_pitch_rad=w.start.pitch_rad)
        noise_seed = self.seed % 2**32  # numpy's seed sequences take no negative numbers
        self.vehicle = Vehicle(vehicle_config, seed=noise_seed, space=self.space)
        arm_w = w.vehicle.arm
        self.arm = ArmBody(self.space, self.vehicle.body, ArmBodyConfig(
            link_lengths_m=arm_w.link_lengths_m, link_masses_kg=arm_w.link_masses_kg,
            mount_local_m=(arm_w.mount_x_m, arm_w.mount_z_m)),
            initial_joint_angles_rad=ARM_START_RAD)
        self.gripper = MagneticGripper(
            self.space, self.arm.end_effector_body, self.arm.end_effector_local_m,
            GripperConfig(tolerance_m=w.vehicle.gripper.tolerance_m,
                          attach_failure_probability=w.faults.attach_failure_probability),
            seed=noise_seed)
        for package, body in zip(w.packages, self.package_bodies, strict=True):
            self.gripper.add_plate(MatingPlate.on_top(body, package.height_m,
                                                      package.mating_plate.width_m))
        bc = self.arm.config
        self.arm_controller = CartesianArmController(PlanarArm(ArmConfig(
            link_lengths_m=bc.link_lengths_m, joint_min_rad=bc.joint_min_rad,
            joint_max_rad=bc.joint_max_rad, max_joint_speed_rad_s=bc.max_joint_speed_rad_s)))
        self._arm_target: tuple[float, float] | None = None  # arm_cartesian's, in the arm frame
        self.camera_config = camera if camera is not None else SimCameraConfig()
        cc = self.camera_config
        self.camera = AnalyticCamera(
            PinholeIntrinsics.from_fov(cc.width_px, cc.height_px, cc.horizontal_fov_rad),
            seed=noise_seed)
        self.controller = AccelerationController(SIM_CONTROLLER_CONFIG)
        self.thrust_gain = ThrustGainEstimator()
        self.contact_force = ContactForceEstimator()
        self._catalogue = SignalCatalogue(
            spec for name, spec in STANDARD_SIGNALS.items() if name not in INTERPRETER_SIGNALS)
        x, _, z = self.vehicle.position_m
        self._mode = "position"  # position | rpyt
        self._target: tuple[float, float, float] = (x, 0.0, z)
        self._yaw_target_rad = vehicle_config.start_yaw_rad
        self._sent: _Rpyt | None = None  # the last command sent to the autopilot
        self._sent_kt = self.thrust_gain.kt
        self._last: tuple[float, dict[str, Any]] | None = None
        self._closed = False
        self._slot_markers = self._make_slot_markers()
        self._package_markers: dict[int, tuple[tuple[float, float, float], Marker]] = {}
        self._frame = -1  # index of the last camera frame
        self._frame_t = 0.0  # its time
        self._detections: tuple[dict[str, Any], ...] = ()  # its records, mission frame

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

    def close(self) -> None:
        self._closed = True

    # ------------------------------------------------------------------ model
    def _step_to(self, t: float) -> None:
        """Step the physics to the last 1 kHz step at or before ``t``: the vehicle's hooks
        around each ``space.step`` and the gripper's update after it."""
        v = self.vehicle
        target = math.floor(t / v.dt_s + 1e-9)
        space, dt = self.space, v.dt_s
        for _ in range(target - v.step_index):
            v.before_physics_step()
            space.step(dt)
            v.after_physics_step()
            self.gripper.update()

    def _arm_loop(self, t: float) -> None:
        """The Cartesian arm controller at the mission rate, towards ``arm_cartesian``."""
        assert self._arm_target is not None
        cmd = self.arm_controller.update(t, self.arm.joint_angles_rad(), self._arm_target)
        self.arm.set_joint_velocity(cmd.joint_velocity_rad_s)

    def _position_loop(self, t: float) -> _Rpyt:
        v = self.vehicle
        imu = v.imu()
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
        imu = self.vehicle.imu()
        kt = self.thrust_gain.update(t, imu.roll_rad, imu.pitch_rad, imu.body_accel_m_s2)
        estimate = self.contact_force.update(t, imu.roll_rad, imu.pitch_rad, imu.yaw_rad,
                                             imu.body_accel_m_s2)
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
        if self.world_model.shelf is None:
            return []
        out = []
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
        e = np.array([eye.x, 0.0, eye.y])
        return look_at(e, e + np.array([math.cos(down), 0.0, -math.sin(down)]))

    def detections(self, t: float) -> list[Any]:
        """The camera's marker detections at ``t`` (sorted by id)."""
        pose = self.camera_pose()
        return self.camera.detect(t, self._candidates(self.marker_list(), pose), pose)

    def _candidates(self, markers: list[Marker], camera_pose: npt.NDArray[np.float64]
                    ) -> list[Marker]:
        """The markers that could be seen or occlude one that is: in front of the camera,
        within its range and within the image's half-diagonal field of view plus a margin
        (the camera's own checks then decide; its noise is drawn per marker id, so this
        cheap pre-filter does not change a detection)."""
        k = self.camera.intrinsics
        half_w, half_h = k.width_px / 2.0 / k.fx_px, k.height_px / 2.0 / k.fy_px
        cone = math.atan(math.hypot(half_w, half_h)) + _CANDIDATE_MARGIN_RAD
        cos_cone = math.cos(min(cone, math.pi / 2))
        max_range = self.camera.noise.max_range_m
        eye = camera_pose[:3, 3]
        axis = camera_pose[:3, 2]
        out = []
        for m in markers:
            d = m.pose[:3, 3] - eye
            dist = float(np.sqrt(d @ d))
            reach = m.side_m  # the printed sheet's half-diagonal is below one side
            if dist > max_range + reach:
                continue
            if dist > reach and float(d @ axis) < cos_cone * dist - reach:
                continue
            out.append(m)
        return out

    def _camera_frame(self, t: float) -> tuple[dict[str, Any], ...]:
        """The detections of the camera frame due at ``t``, or of the last one (as records in
        the mission frame, the ``camera.detections`` signal; their ``age`` is set by the
        caller)."""
        frame = math.floor(t * self.camera_config.rate_hz + 1e-9)
        if frame != self._frame:
            self._frame, self._frame_t = frame, t
            pose = self.camera_pose()
            records = []
            for d in self.detections(t):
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

    def _values(self, t: float, kt: float, estimate: npt.NDArray[np.float64]
                ) -> dict[str, Any]:
        values: dict[str, Any] = dict(self.vehicle.signals())
        assert set(values) == set(SIGNAL_NAMES)
        mass = self.vehicle.config.mass_kg
        fx, fy, fz = (float(c) * mass for c in estimate)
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
            "depth.points": (),
            "estimator.thrust_gain": kt,
            "estimator.contact_force.x": fx,
            "estimator.contact_force.y": fy,
            "estimator.contact_force.z": fz,
            "estimator.contact_force": math.sqrt(fx * fx + fy * fy + fz * fz),
            "tracking.error": tracking,
        })
        return values

    # ------------------------------------------------------------------ commands
    def _apply(self, key: str, value: Any) -> str | None:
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
            self.arm.set_power(value)
        elif key == "gripper":
            if value != "release":
                return f"gripper must be \"release\", got {value!r}"
            self.gripper.release()
        else:
            return (f"the sim adapter has no command '{key}'; "
                    + suggestion_hint(key, COMMANDS, "commands"))
        return None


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
