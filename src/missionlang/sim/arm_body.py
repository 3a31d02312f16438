"""The 2-DoF arm as pymunk bodies (issue 5, item 3; docs/sim_manipulation.md).

Owns :class:`ArmBody` and :class:`ArmBodyConfig`: two link bodies jointed to a parent body (the
vehicle) with :class:`pymunk.PivotJoint`, driven by :class:`pymunk.SimpleMotor` constraints
(joint-velocity commands with a bounded motor torque) and held inside the joint range by
:class:`pymunk.RotaryLimitJoint`. Nothing is teleported: the links move because the motors
apply torques, so the arm's weight, an attached package and contacts act on the parent through
the joints.

Angles follow :mod:`missionlang.control.arm`: q1 is link 1's angle from the arm's x axis, q2 is
link 2's angle from link 1, counterclockwise positive in the pymunk plane. The arm's x axis is
the parent's local x axis turned by ``base_angle_rad`` (−π/2, straight down, by default), so
:meth:`ArmBody.joint_angles_rad` can go straight into
:meth:`~missionlang.control.arm.CartesianArmController.update` and its joint velocities into
:meth:`ArmBody.set_joint_velocity`.

Imports the standard library, numpy and pymunk; must not import the interpreter, the runner,
the adapters, the CLI or cv2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pymunk

__all__ = ["ArmBody", "ArmBodyConfig"]

Vec = npt.NDArray[np.float64]

_FLOAT64 = np.dtype(np.float64)


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` on floats: min(max(x, low), high), a tie going to the bound, NaN x kept."""
    x = low if low >= x else x
    return high if high <= x else x


def _check_pair(name: str, value: tuple[float, float], *, positive: bool = False) -> None:
    if len(value) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and math.isfinite(v) for v in value):
        raise ValueError(f"{name} must be two finite numbers, got {value!r}")
    if positive and not all(v > 0.0 for v in value):
        raise ValueError(f"{name} must be positive, got {value!r}")


@dataclass(frozen=True)
class ArmBodyConfig:
    """Geometry, masses, limits and motors of the simulated arm."""

    link_lengths_m: tuple[float, float] = (0.255, 0.296)  # aa §7.2, as control/arm.py
    link_masses_kg: tuple[float, float] = (0.04, 0.03)  # the world file's defaults (world.py)
    # The shoulder in the parent's local frame (the world file's default mount: 10 cm below).
    mount_local_m: tuple[float, float] = (0.0, -0.10)
    # The arm's x axis relative to the parent's x axis: −π/2 points the stretched arm down.
    base_angle_rad: float = -math.pi / 2
    # As control/arm.py ArmConfig (mine there: half a turn each way, the elbow not folded).
    joint_min_rad: tuple[float, float] = (-math.pi, -(math.pi - 0.05))
    joint_max_rad: tuple[float, float] = (math.pi, math.pi - 0.05)
    max_joint_speed_rad_s: tuple[float, float] = (0.7, 0.7)  # aa §7.1, as control/arm.py
    # N·m per joint (mine): about three times the static torque of both links and a 170 g
    # package held stretched out horizontally (≈ 1.1 N·m at the shoulder).
    max_motor_torque_n_m: tuple[float, float] = (3.0, 2.0)
    link_radius_m: float = 0.01  # the links' collision thickness (mine)
    friction: float = 0.6  # the links against the world (mine)
    # Shape filter group shared by the links and the parent's shapes so the arm does not
    # collide with its own vehicle (pymunk: shapes in one non-zero group never collide).
    filter_group: int = 1

    def __post_init__(self) -> None:
        _check_pair("link_lengths_m", self.link_lengths_m, positive=True)
        _check_pair("link_masses_kg", self.link_masses_kg, positive=True)
        _check_pair("mount_local_m", self.mount_local_m)
        _check_pair("joint_min_rad", self.joint_min_rad)
        _check_pair("joint_max_rad", self.joint_max_rad)
        _check_pair("max_joint_speed_rad_s", self.max_joint_speed_rad_s, positive=True)
        _check_pair("max_motor_torque_n_m", self.max_motor_torque_n_m, positive=True)
        for i in range(2):
            if not self.joint_min_rad[i] < self.joint_max_rad[i]:
                raise ValueError(f"joint {i + 1}: joint_min_rad must be below joint_max_rad")
        if not math.isfinite(self.base_angle_rad):
            raise ValueError(f"base_angle_rad must be finite, got {self.base_angle_rad!r}")
        if not (math.isfinite(self.link_radius_m) and self.link_radius_m > 0.0):
            raise ValueError(f"link_radius_m must be positive, got {self.link_radius_m!r}")
        if not (math.isfinite(self.friction) and self.friction >= 0.0):
            raise ValueError(f"friction must be non-negative, got {self.friction!r}")
        if isinstance(self.filter_group, bool) or not isinstance(self.filter_group, int) \
                or self.filter_group < 1:
            raise ValueError(f"filter_group must be a positive int, got {self.filter_group!r}")


class ArmBody:
    """Two link bodies on a parent body, in the parent's space.

    The arm starts at ``initial_joint_angles_rad`` (placed there once, at construction) with
    power on and zero joint-velocity command, so the motors hold it still. The parent's shapes
    get the arm's filter group (see :attr:`ArmBodyConfig.filter_group`).
    """

    def __init__(self, space: pymunk.Space, parent: pymunk.Body,
                 config: ArmBodyConfig | None = None,
                 initial_joint_angles_rad: tuple[float, float] = (0.0, 0.0)) -> None:
        self.config = config if config is not None else ArmBodyConfig()
        cfg = self.config
        self.space = space
        self.parent = parent
        self.l1_m, self.l2_m = (float(v) for v in cfg.link_lengths_m)
        q1, q2 = (float(v) for v in initial_joint_angles_rad)
        if not (cfg.joint_min_rad[0] <= q1 <= cfg.joint_max_rad[0]
                and cfg.joint_min_rad[1] <= q2 <= cfg.joint_max_rad[1]):
            raise ValueError(f"initial_joint_angles_rad {initial_joint_angles_rad!r} are "
                             "outside the joint limits")
        group_filter = pymunk.ShapeFilter(group=cfg.filter_group)
        for shape in parent.shapes:
            shape.filter = group_filter

        shoulder = parent.local_to_world(cfg.mount_local_m)
        angle1 = parent.angle + cfg.base_angle_rad + q1
        angle2 = angle1 + q2
        self.link1 = self._make_link(cfg.link_masses_kg[0], self.l1_m, shoulder, angle1,
                                     group_filter)
        elbow = self.link1.local_to_world((self.l1_m / 2, 0.0))
        self.link2 = self._make_link(cfg.link_masses_kg[1], self.l2_m, elbow, angle2,
                                     group_filter)
        for link in (self.link1, self.link2):
            link.velocity = parent.velocity_at_world_point(link.position)
            link.angular_velocity = parent.angular_velocity

        shoulder_pivot = pymunk.PivotJoint(parent, self.link1, cfg.mount_local_m,
                                           (-self.l1_m / 2, 0.0))
        elbow_pivot = pymunk.PivotJoint(self.link1, self.link2, (self.l1_m / 2, 0.0),
                                        (-self.l2_m / 2, 0.0))
        # RotaryLimitJoint bounds b.angle − a.angle.
        limit1 = pymunk.RotaryLimitJoint(parent, self.link1,
                                         cfg.base_angle_rad + cfg.joint_min_rad[0],
                                         cfg.base_angle_rad + cfg.joint_max_rad[0])
        limit2 = pymunk.RotaryLimitJoint(self.link1, self.link2, cfg.joint_min_rad[1],
                                         cfg.joint_max_rad[1])
        # SimpleMotor drives b.w − a.w to −rate (checked in tests/test_sim_arm.py).
        self.motors = (pymunk.SimpleMotor(parent, self.link1, 0.0),
                       pymunk.SimpleMotor(self.link1, self.link2, 0.0))
        self.constraints: tuple[pymunk.Constraint, ...] = (
            shoulder_pivot, elbow_pivot, limit1, limit2, *self.motors)
        for constraint in self.constraints:
            constraint.collide_bodies = False
        space.add(*self.constraints)
        self._powered = True
        self._command_rad_s = np.zeros(2)
        self.set_power(True)

    def _make_link(self, mass_kg: float, length_m: float, start: pymunk.Vec2d, angle: float,
                   shape_filter: pymunk.ShapeFilter) -> pymunk.Body:
        r = self.config.link_radius_m
        moment = pymunk.moment_for_segment(mass_kg, (-length_m / 2, 0.0), (length_m / 2, 0.0),
                                           r)
        body = pymunk.Body(mass_kg, moment)
        body.angle = angle
        body.position = start + pymunk.Vec2d(length_m / 2, 0.0).rotated(angle)
        shape = pymunk.Segment(body, (-length_m / 2, 0.0), (length_m / 2, 0.0), r)
        shape.friction = self.config.friction
        shape.filter = shape_filter
        self.space.add(body, shape)
        return body

    # ------------------------------------------------------------------ commands

    @property
    def powered(self) -> bool:
        return self._powered

    def set_power(self, on: bool) -> None:
        """Motors on (each up to its ``max_motor_torque_n_m``) or off (no torque at all: the
        links swing freely on their pivots, inside the joint limits)."""
        self._powered = bool(on)
        for motor, torque in zip(self.motors, self.config.max_motor_torque_n_m, strict=True):
            motor.max_force = float(torque) if self._powered else 0.0

    def set_joint_velocity(self, joint_velocity_rad_s: npt.ArrayLike) -> None:
        """Command the joint speeds (rad/s), each clipped to ``max_joint_speed_rad_s``. The
        motors reach them within their torque; the rotary limits stop the joints at the
        range's ends whatever the command."""
        # Called every tick by the arm loop: the common inputs (a float64 array of shape (2,),
        # a tuple or list of two floats) skip numpy; the clip is np.clip's, on floats.
        value: Any = joint_velocity_rad_s
        kind = type(value)
        if kind is np.ndarray and value.dtype is _FLOAT64 and value.shape == (2,):
            qdot1, qdot2 = value.tolist()
        elif (kind is tuple or kind is list) and len(value) == 2 \
                and type(value[0]) is float and type(value[1]) is float:
            qdot1, qdot2 = value
        else:
            array = np.array(value, dtype=np.float64).reshape(-1)
            if array.shape != (2,):
                raise ValueError(f"joint_velocity_rad_s must be two finite numbers, got "
                                 f"{joint_velocity_rad_s!r}")
            qdot1, qdot2 = array.tolist()
        if not (math.isfinite(qdot1) and math.isfinite(qdot2)):
            raise ValueError(f"joint_velocity_rad_s must be two finite numbers, got "
                             f"{joint_velocity_rad_s!r}")
        vmax1, vmax2 = (float(v) for v in self.config.max_joint_speed_rad_s)
        qdot1 = _clip(qdot1, -vmax1, vmax1)
        qdot2 = _clip(qdot2, -vmax2, vmax2)
        self._command_rad_s = np.array([qdot1, qdot2])
        self.motors[0].rate = -qdot1
        self.motors[1].rate = -qdot2

    @property
    def joint_velocity_command_rad_s(self) -> Vec:
        """The last commanded joint speeds, after the speed clip."""
        return self._command_rad_s.copy()

    # ------------------------------------------------------------------ read-out

    def joint_angles_rad(self) -> Vec:
        """(q1, q2) now, in the frames of the module docstring."""
        q1 = self.link1.angle - self.parent.angle - self.config.base_angle_rad
        q2 = self.link2.angle - self.link1.angle
        return np.array([q1, q2])

    def joint_speeds_rad_s(self) -> Vec:
        """(dq1/dt, dq2/dt) now."""
        return np.array([self.link1.angular_velocity - self.parent.angular_velocity,
                         self.link2.angular_velocity - self.link1.angular_velocity])

    @property
    def end_effector_body(self) -> pymunk.Body:
        """The body that carries the end effector (link 2), for the gripper."""
        return self.link2

    @property
    def end_effector_local_m(self) -> tuple[float, float]:
        """The end effector in link 2's local frame (its far end)."""
        return (self.l2_m / 2, 0.0)

    def end_effector_world_m(self) -> tuple[float, float]:
        """The end effector in the world (pymunk x, z)."""
        p = self.link2.local_to_world(self.end_effector_local_m)
        return float(p.x), float(p.y)

    def end_effector_arm_frame_m(self) -> Vec:
        """The end effector in the arm's own plane (origin at the shoulder, the frame of
        :class:`~missionlang.control.arm.PlanarArm`), from the bodies' actual poses."""
        tip = self.link2.local_to_world(self.end_effector_local_m)
        shoulder = self.parent.local_to_world(self.config.mount_local_m)
        rel = (tip - shoulder).rotated(-(self.parent.angle + self.config.base_angle_rad))
        return np.array([float(rel.x), float(rel.y)])

    @property
    def total_mass_kg(self) -> float:
        return float(self.link1.mass + self.link2.mass)
