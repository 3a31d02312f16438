"""Visual-servoing math: goals relative to a marker, and a relative-pose tracking controller.

Owns (1) the frame algebra that turns a marker seen by the camera and a goal given in the
marker's frame into a target in the vehicle-centred, world-aligned frame (aa §6.5, the
original's "rotation-compensated" frame), and (2) :class:`RelativePoseController`, the
original's RPYT relative-pose cascade (aa §6.5, §6.1, §6.2): a saturated proportional position
loop gives a velocity reference, a PI velocity loop gives the desired acceleration a_d of the
paper's eq. 1, limited in norm, ready for the acceleration-based controller's eq. 3-5.

Frames (right-handed; a transform ``T_a_b`` maps coordinates in frame b to frame a):

* **W**, world: z up, gravity (0, 0, -9.81) m/s^2.
* **B**, body: origin at the vehicle, x forward, y left, z up (along the thrust);
  ``R_W_B = Rz(yaw) Ry(pitch) Rx(roll)`` (ZYX, paper eq. 2), as the IMU reports it.
* **C**, camera: the tracker's optical frame (x right, y down, z along the optical axis);
  ``T_B_C`` is the camera's mounting (the original's ``camera_transform``).
* **K**, marker as the tracker reports it (``T_C_K``); ``T_K_M`` (the original's
  ``tracking_offset_transform``) re-orients it into **M**, the marker frame goals are given in
  (for Alvar markers a roll of -90 deg makes M's z point up, y into the wall; aa §6.5).
* **V**, vehicle-centred world-aligned frame: origin at the vehicle, axes parallel to W. The
  marker in V is ``T_V_M = [R_W_B, 0] T_B_C T_C_K T_K_M``, of which only position and yaw are
  kept (roll and pitch set to 0): this removes the vehicle's own roll and pitch from what the
  camera sees, so a tilting vehicle sees a still marker still. The vehicle itself is at the
  origin of V with yaw ``yaw``; no global position is needed (aa §6.5).

A goal ``G`` (x, y, z, yaw) in M gives the desired vehicle pose ``D = T_V_M G`` in V; the
position error is D's position itself, the yaw error ``wrap(yaw_D - yaw)``.

Imports numpy only. Must not import ``missionlang.control.acceleration`` (the acceleration
controller this feeds: :class:`ServoCommand` is all it needs), the estimation package, the
interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "ALVAR_MARKER_OFFSET",
    "FORWARD_CAMERA",
    "PoseYaw",
    "RelativePoseConfig",
    "RelativePoseController",
    "ServoCommand",
    "VisualServoFrames",
    "euler_zyx",
    "goal_in_marker_frame",
    "goal_in_vehicle_frame",
    "invert_transform",
    "make_transform",
    "marker_in_vehicle_frame",
    "rotation_zyx",
    "wrap_rad",
]

Vec = npt.NDArray[np.float64]
Mat = npt.NDArray[np.float64]


# ----------------------------------------------------------------------------- frame algebra

def wrap_rad(angle: float) -> float:
    """Angle in [-pi, pi) (the original's yaw wrap, aa §6.1)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def rotation_zyx(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Mat:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def euler_zyx(rotation: Any) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a rotation matrix, the inverse of :func:`rotation_zyx`
    (pitch in [-pi/2, pi/2]; at pitch = +/-pi/2 roll is reported as 0)."""
    r = _matrix("rotation", rotation, (3, 3))
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # gimbal lock: only roll - yaw is defined
        return 0.0, pitch, math.atan2(-r[0, 1], r[1, 1])
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def make_transform(rotation: Any, translation_m: Any) -> Mat:
    """The 4 x 4 homogeneous transform of a rotation and a translation."""
    transform = np.eye(4)
    transform[:3, :3] = _matrix("rotation", rotation, (3, 3))
    transform[:3, 3] = _matrix("translation_m", translation_m, (3,))
    return transform


def invert_transform(transform: Any) -> Mat:
    """T^-1 = [R^T, -R^T t] (exact for rigid transforms, no general inverse)."""
    t = _matrix("transform", transform, (4, 4))
    rotation_t = t[:3, :3].T
    return make_transform(rotation_t, -rotation_t @ t[:3, 3])


@dataclass(frozen=True)
class PoseYaw:
    """A position (m) and a yaw (rad) about z: the original's PositionYaw."""

    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "z_m", "yaw_rad"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value):
                raise ValueError(f"PoseYaw.{name} must be finite, got {value!r}")

    @property
    def position_m(self) -> Vec:
        return np.array([self.x_m, self.y_m, self.z_m])

    def to_transform(self) -> Mat:
        return make_transform(rotation_zyx(0.0, 0.0, self.yaw_rad), self.position_m)

    @classmethod
    def from_transform(cls, transform: Any) -> PoseYaw:
        """Position and yaw of a transform; its roll and pitch are dropped."""
        t = _matrix("transform", transform, (4, 4))
        yaw = euler_zyx(t[:3, :3])[2]
        return cls(float(t[0, 3]), float(t[1, 3]), float(t[2, 3]), yaw)

    def compose(self, other: PoseYaw) -> PoseYaw:
        """``self * other``: ``other`` is given in the frame ``self`` describes."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return PoseYaw(self.x_m + c * other.x_m - s * other.y_m,
                       self.y_m + s * other.x_m + c * other.y_m,
                       self.z_m + other.z_m,
                       wrap_rad(self.yaw_rad + other.yaw_rad))

    def inverse(self) -> PoseYaw:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return PoseYaw(-(c * self.x_m + s * self.y_m), -(-s * self.x_m + c * self.y_m),
                       -self.z_m, wrap_rad(-self.yaw_rad))


#: A forward-looking camera at the body origin: optical axis along body x, image x to the
#: body's right, image y down. As (x, y, z, roll, pitch, yaw): (0, 0, 0, -pi/2, 0, -pi/2).
FORWARD_CAMERA: tuple[float, float, float, float, float, float] = (
    0.0, 0.0, 0.0, -math.pi / 2, 0.0, -math.pi / 2)
#: The original's tracking_offset_transform for Alvar markers: roll -90 deg (aa §6.5). It takes
#: the tracker's marker frame (z out of the marker face, y up the face) to one with z up and
#: y into the wall, so the deployed goals (e.g. pick (0.03, -0.68, 0.28, pi/2), aa §7.2) put
#: the vehicle 0.68 m out from the marker, facing it.
ALVAR_MARKER_OFFSET: tuple[float, float, float, float, float, float] = (
    0.0, 0.0, 0.0, -math.pi / 2, 0.0, 0.0)


def _pose6_transform(name: str, pose: tuple[float, ...]) -> Mat:
    if len(pose) != 6 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                 and math.isfinite(v) for v in pose):
        raise ValueError(f"{name} must be 6 finite numbers (x, y, z in m, roll, pitch, yaw in "
                         f"rad), got {pose!r}")
    x, y, z, roll, pitch, yaw = pose
    return make_transform(rotation_zyx(roll, pitch, yaw), [x, y, z])


@dataclass(frozen=True)
class VisualServoFrames:
    """Fixed transforms of the visual-servoing chain, each as (x, y, z [m], roll, pitch,
    yaw [rad]) with ZYX angles. The original's deployed camera_transform is not in the
    reference, so the default camera is :data:`FORWARD_CAMERA` (mine) and the default marker
    offset the identity; use :data:`ALVAR_MARKER_OFFSET` for Alvar markers."""

    camera_in_body: tuple[float, float, float, float, float, float] = FORWARD_CAMERA
    marker_offset: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def __post_init__(self) -> None:
        _pose6_transform("camera_in_body", self.camera_in_body)
        _pose6_transform("marker_offset", self.marker_offset)

    def body_from_camera(self) -> Mat:
        """T_B_C."""
        return _pose6_transform("camera_in_body", self.camera_in_body)

    def tracked_from_marker(self) -> Mat:
        """T_K_M."""
        return _pose6_transform("marker_offset", self.marker_offset)


def marker_in_vehicle_frame(marker_in_camera: Any, roll_rad: float, pitch_rad: float,
                            yaw_rad: float, frames: VisualServoFrames | None = None) -> PoseYaw:
    """The marker's position and yaw in V, from the tracker's ``T_C_K`` and the attitude the
    IMU reports: ``T_V_M = [R_W_B, 0] T_B_C T_C_K T_K_M`` with roll and pitch dropped."""
    frames = frames if frames is not None else VisualServoFrames()
    for name, value in (("roll_rad", roll_rad), ("pitch_rad", pitch_rad), ("yaw_rad", yaw_rad)):
        if isinstance(value, bool) or not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    camera = _matrix("marker_in_camera", marker_in_camera, (4, 4))
    attitude = make_transform(rotation_zyx(roll_rad, pitch_rad, yaw_rad), np.zeros(3))
    chain = attitude @ frames.body_from_camera() @ camera @ frames.tracked_from_marker()
    return PoseYaw.from_transform(chain)


def goal_in_vehicle_frame(marker: PoseYaw, goal_in_marker: PoseYaw) -> PoseYaw:
    """The desired vehicle pose D in V for a goal given in the marker frame: ``marker * goal``
    (aa §6.5)."""
    return marker.compose(goal_in_marker)


def goal_in_marker_frame(target: PoseYaw, marker: PoseYaw) -> PoseYaw:
    """The inverse of :func:`goal_in_vehicle_frame`: a V-frame pose expressed in the marker
    frame (e.g. where the vehicle is now relative to the marker: pass ``PoseYaw(0, 0, 0,
    yaw)``), the original's debug "error in the marker frame"."""
    return marker.inverse().compose(target)


# ----------------------------------------------------------------------------- the controller

@dataclass(frozen=True)
class RelativePoseConfig:
    """Gains and limits of the relative-pose cascade. Defaults are the deployed Matrice
    visual-servoing values (aa §7.2 "Visual-servoing relative pose"); the proto defaults
    (aa §6.1, §6.2: position gains 0.1, kp 1, max_acc_norm 0.5) give a 10 s time constant."""

    position_gain_per_s: float = 1.0  # aa §7.2 VS relative pose gain 1.0
    z_gain_per_s: float = 1.0  # aa §7.2 VS relative pose z gain 1.0
    yaw_gain_per_s: float = 0.6  # aa §7.2 VS relative pose yaw gain 0.6
    max_velocity_m_s: float = 0.3  # aa §7.2 vmax 0.3 (per component, aa §6.1)
    max_yaw_rate_rad_s: float = 0.3  # aa §7.2 yaw rate 0.3
    velocity_gain_xy_per_s: float = 4.0  # aa §7.2 VS RPYT velocity kp_xy 4
    velocity_gain_z_per_s: float = 5.0  # aa §7.2 VS RPYT velocity kp_z 5
    velocity_i_gain_xy_per_s2: float = 0.5  # aa §7.2 VS RPYT velocity ki_xy 0.5
    velocity_i_gain_z_per_s2: float = 0.0  # aa §6.2 default ki 0 (none deployed for z)
    max_acc_norm_m_s2: float = 0.8  # aa §7.2 VS RPYT velocity max_acc 0.8
    tolerance_m: float = 0.1  # aa §7.2 VS relative pose tolerance 0.1 (per axis)
    yaw_tolerance_rad: float = 0.1  # aa §6.1 yaw_tol default 0.1
    velocity_tolerance_m_s: float = 0.1  # aa §7.1 quad MPC velocity tolerance 0.1 (per axis)

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("max_velocity_m_s", "max_yaw_rate_rad_s", "max_acc_norm_m_s2",
                     "tolerance_m", "yaw_tolerance_rad", "velocity_tolerance_m_s"):
            if getattr(self, name) == 0.0:
                raise ValueError(f"{name} must be > 0")


@dataclass(frozen=True)
class ServoCommand:
    """One output of :class:`RelativePoseController`, all in V (world axes, vehicle at 0).

    ``acceleration_m_s2`` is a_d of the paper's eq. 1: the desired acceleration *without*
    gravity, to be turned into roll, pitch and thrust by eq. 3-5 for the current yaw
    (``rpyt_from_acceleration(cmd.acceleration_m_s2, yaw)`` of the acceleration module), with
    ``yaw_rate_rad_s`` as the yaw-rate command. The other fields are the loop's intermediate
    values, for logs, convergence checks, or a consumer that closes its own loop on the
    reference (position error = p_r - p with p = 0, and the velocity reference).
    """

    acceleration_m_s2: Vec
    yaw_rate_rad_s: float
    velocity_ref_m_s: Vec
    position_error_m: Vec
    yaw_error_rad: float
    converged: bool
    tracking: bool  # False: no target this tick, the command brakes to a stop
    integral_m: Vec = field(default_factory=lambda: np.zeros(3))  # integral of v_ref - v


class RelativePoseController:
    """Drives the vehicle to a target pose given in V (see the module docstring).

    ``update(t, target, velocity, yaw)``: ``target`` from :func:`goal_in_vehicle_frame` (or
    None when the marker is not seen), ``velocity`` the vehicle's velocity in world axes,
    ``yaw`` its yaw. Time is explicit: the velocity integrator advances by the difference of
    successive ``t_s`` (nothing on the first call after :meth:`reset`).
    """

    def __init__(self, config: RelativePoseConfig | None = None) -> None:
        self.config = config if config is not None else RelativePoseConfig()
        self._integral = np.zeros(3)  # integral of the velocity error (m)
        self._last_t_s: float | None = None

    def reset(self) -> None:
        """Clear the integrator and the time history (the original resets the relative-pose
        integrators on every visual-servoing goal, aa §4.4-4.5)."""
        self._integral = np.zeros(3)
        self._last_t_s = None

    def update(self, t_s: float, target: PoseYaw | None, velocity_m_s: Any, yaw_rad: float
               ) -> ServoCommand:
        cfg = self.config
        if isinstance(t_s, bool) or not math.isfinite(t_s):
            raise ValueError(f"t_s must be finite, got {t_s!r}")
        if isinstance(yaw_rad, bool) or not math.isfinite(yaw_rad):
            raise ValueError(f"yaw_rad must be finite, got {yaw_rad!r}")
        if self._last_t_s is not None and t_s < self._last_t_s:
            raise ValueError(f"time went backwards: t_s={t_s!r} after {self._last_t_s!r}")
        velocity = _matrix("velocity_m_s", velocity_m_s, (3,))
        dt_s = 0.0 if self._last_t_s is None else t_s - self._last_t_s
        self._last_t_s = float(t_s)
        kv = np.array([cfg.velocity_gain_xy_per_s] * 2 + [cfg.velocity_gain_z_per_s])

        if target is None:
            # Mine: without a marker, brake on the velocity loop and hold the integrator; the
            # original instead turns the controller Critical (aa §6.5) - the mission decides.
            braking = self._limit_norm(-kv * velocity)
            zero = np.zeros(3)
            return ServoCommand(braking, 0.0, zero, zero, 0.0, False, False,
                                self._integral.copy())

        error = target.position_m  # the vehicle is at the origin of V
        kp = np.array([cfg.position_gain_per_s] * 2 + [cfg.z_gain_per_s])
        velocity_ref = np.clip(kp * error, -cfg.max_velocity_m_s, cfg.max_velocity_m_s)
        velocity_error = velocity_ref - velocity
        ki = np.array([cfg.velocity_i_gain_xy_per_s2] * 2 + [cfg.velocity_i_gain_z_per_s2])
        self._integral += velocity_error * dt_s
        # Mine (the original has no anti-windup here): the integral term alone may not exceed
        # the acceleration limit, so a long saturation cannot wind it up without bound.
        with np.errstate(divide="ignore"):
            bound = np.where(ki > 0.0, cfg.max_acc_norm_m_s2 / ki, 0.0)
        self._integral = np.clip(self._integral, -bound, bound)
        acceleration = self._limit_norm(kv * velocity_error + ki * self._integral)

        yaw_error = wrap_rad(target.yaw_rad - yaw_rad)
        yaw_rate = float(np.clip(cfg.yaw_gain_per_s * yaw_error, -cfg.max_yaw_rate_rad_s,
                                 cfg.max_yaw_rate_rad_s))
        converged = bool(np.all(np.abs(error) <= cfg.tolerance_m)
                         and abs(yaw_error) <= cfg.yaw_tolerance_rad
                         and np.all(np.abs(velocity) < cfg.velocity_tolerance_m_s))
        return ServoCommand(acceleration, yaw_rate, velocity_ref, error.copy(), yaw_error,
                            converged, True, self._integral.copy())

    def _limit_norm(self, acceleration: Vec) -> Vec:
        norm = float(np.linalg.norm(acceleration))
        limit = self.config.max_acc_norm_m_s2
        return acceleration * (limit / norm) if norm > limit else acceleration


# ----------------------------------------------------------------------------- helpers

def _matrix(name: str, value: Any, shape: tuple[int, ...]) -> Mat:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers of shape {shape}, got "
                         f"{value!r}") from None
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array
