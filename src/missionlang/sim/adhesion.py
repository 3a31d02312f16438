"""The adhesive sensor payload on the wall (issue 5, item 4; docs/sim_manipulation.md).

Owns :class:`AdhesivePayload` and :class:`AdhesionConfig`. The payload sticks only when the
normal contact force between its shape and the wall's, measured from pymunk's collision
impulses (a ``post_solve`` handler reads each arbiter's ``total_impulse``, projects it on the
contact normal and divides by the step), has stayed at or above ``force_threshold_n`` for
``dwell_time_s`` without a break; that press is one attempt, which fails with
``failure_probability`` drawn from the seed. A stuck payload is held by two
:class:`pymunk.PivotJoint` s to the wall body, each with half of ``hold_force_n`` as its
``max_force``: a pull below the hold force is resisted, a stronger one stretches the joints
past ``break_distance_m`` and the bond breaks. :meth:`AdhesivePayload.detach` removes it on
command.

The payload and wall shapes get the collision types :data:`PAYLOAD_COLLISION_TYPE` and
:data:`WALL_COLLISION_TYPE` here (overwriting theirs) so the handler sees exactly their
contacts. Call :meth:`AdhesivePayload.update` after every physics step.

Imports the standard library and pymunk; must not import the interpreter, the runner, the
adapters, the CLI or cv2.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Any

import pymunk

__all__ = ["PAYLOAD_COLLISION_TYPE", "WALL_COLLISION_TYPE", "AdhesionConfig",
           "AdhesivePayload"]

PAYLOAD_COLLISION_TYPE = 0x5A01
WALL_COLLISION_TYPE = 0x5A02


@dataclass(frozen=True)
class AdhesionConfig:
    """The adhesive's threshold, dwell, hold and failure model (the world file's
    ``wall.payload``: :class:`missionlang.sim.world.AdhesivePayload`)."""

    force_threshold_n: float = 5.0
    dwell_time_s: float = 0.5
    hold_force_n: float = 20.0  # the world file's default
    failure_probability: float = 0.0
    # How far the bond stretches before it counts as broken (mine: 5 mm; a held bond
    # stretches well under a millimetre).
    break_distance_m: float = 0.005
    # The two bond points either side of the contact point along the wall (mine).
    bond_half_span_m: float = 0.01

    def __post_init__(self) -> None:
        for name in ("force_threshold_n", "dwell_time_s", "hold_force_n", "break_distance_m",
                     "bond_half_span_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        if not 0.0 <= self.failure_probability <= 1.0:
            raise ValueError(f"failure_probability must be in [0, 1], got "
                             f"{self.failure_probability!r}")


class AdhesivePayload:
    """The payload ``payload_shape`` (on a dynamic body) and the wall ``wall_shape`` (on the
    space's static body or another static body) in ``space``."""

    def __init__(self, space: pymunk.Space, payload_shape: pymunk.Shape,
                 wall_shape: pymunk.Shape, config: AdhesionConfig | None = None, *,
                 seed: int = 0) -> None:
        self.config = config if config is not None else AdhesionConfig()
        self.space = space
        self.payload_shape = payload_shape
        self.wall_shape = wall_shape
        if payload_shape.body is None or wall_shape.body is None:
            raise ValueError("payload_shape and wall_shape must be attached to bodies")
        self.payload_body: pymunk.Body = payload_shape.body
        self.wall_body: pymunk.Body = wall_shape.body
        self.seed = int(seed)
        self._rng = random.Random(self.seed)
        payload_shape.collision_type = PAYLOAD_COLLISION_TYPE
        wall_shape.collision_type = WALL_COLLISION_TYPE
        space.on_collision(PAYLOAD_COLLISION_TYPE, WALL_COLLISION_TYPE,
                           post_solve=self._post_solve)
        self._step_force_n = 0.0
        self._step_point: pymunk.Vec2d | None = None
        self._step_normal: pymunk.Vec2d | None = None
        self.normal_force_n = 0.0  # the last completed step's normal force
        self.pressed_time_s = 0.0  # how long the force has stayed above the threshold
        self._attempted = False  # this press has had its attempt
        self._joints: tuple[pymunk.PivotJoint, ...] = ()
        self._anchor_pairs: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = ()
        self.attempts = 0
        self.failures = 0
        self.broken = False  # the last bond came off under a pull

    def _post_solve(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        dt = space.current_time_step
        if dt <= 0.0:
            return
        normal = arbiter.normal
        force = abs(arbiter.total_impulse.dot(normal)) / dt
        self._step_force_n += force
        points = arbiter.contact_point_set.points
        if points:  # the middle of the contact patch
            total = pymunk.Vec2d(0.0, 0.0)
            for contact in points:
                total += (contact.point_a + contact.point_b) / 2
            self._step_point = total / len(points)
            self._step_normal = normal

    @property
    def stuck(self) -> bool:
        return bool(self._joints)

    def update(self) -> None:
        """After a physics step: take the step's normal force, advance the dwell timer, stick
        when it completes, and break a bond stretched past ``break_distance_m``."""
        cfg = self.config
        dt = self.space.current_time_step
        self.normal_force_n = self._step_force_n
        point, normal = self._step_point, self._step_normal
        self._step_force_n = 0.0
        self._step_point = self._step_normal = None
        if self._joints:
            if self._stretch_m() > cfg.break_distance_m:
                self.space.remove(*self._joints)
                self._joints = ()
                self.broken = True
            return
        if self.normal_force_n >= cfg.force_threshold_n:
            self.pressed_time_s += dt
        else:
            self.pressed_time_s = 0.0
            self._attempted = False
            return
        if self._attempted or self.pressed_time_s < cfg.dwell_time_s - 1e-9 \
                or point is None or normal is None:
            return
        self._attempted = True
        self.attempts += 1
        if self._rng.random() < cfg.failure_probability:
            self.failures += 1
            return
        self._stick(point, normal)

    def _stick(self, point: pymunk.Vec2d, normal: pymunk.Vec2d) -> None:
        tangent = normal.perpendicular() * self.config.bond_half_span_m
        joints = []
        pairs = []
        for world_point in (point + tangent, point - tangent):
            joint = pymunk.PivotJoint(self.wall_body, self.payload_body, world_point)
            joint.max_force = self.config.hold_force_n / 2
            joint.collide_bodies = True
            joints.append(joint)
            a = self.wall_body.world_to_local(world_point)
            b = self.payload_body.world_to_local(world_point)
            pairs.append(((float(a.x), float(a.y)), (float(b.x), float(b.y))))
        self._joints = tuple(joints)
        self._anchor_pairs = tuple(pairs)
        self.broken = False
        self.space.add(*self._joints)

    def _stretch_m(self) -> float:
        worst = 0.0
        for anchor_wall, anchor_payload in self._anchor_pairs:
            a = self.wall_body.local_to_world(anchor_wall)
            b = self.payload_body.local_to_world(anchor_payload)
            worst = max(worst, (a - b).length)
        return worst

    def detach(self) -> bool:
        """Remove the bond on command; returns whether the payload was stuck."""
        if not self._joints:
            return False
        self.space.remove(*self._joints)
        self._joints = ()
        self.pressed_time_s = 0.0
        self._attempted = True  # the press that is still going on does not stick it again
        return True
