"""The magnetic gripper at the arm's end effector (issue 5, item 3; docs/sim_manipulation.md).

Owns :class:`MagneticGripper`, its :class:`GripperConfig` and :class:`MatingPlate` (a plate on
a package body, in that body's frame). The gripper adds a small round pad at the end effector;
after every physics step :meth:`MagneticGripper.update` checks, by distance along and across
each registered plate, whether the pad is pressed on a plate (the momentary switch) and, when
it lands within the lateral tolerance of the plate's centre, attaches the package with a rigid
pair of constraints (a :class:`pymunk.PivotJoint` at the pad and a :class:`pymunk.GearJoint`
that locks the relative angle). Each landing is one attach attempt, which fails with the
configured probability drawn from the seed. :meth:`MagneticGripper.release` flips the polarity:
the joints go and an impulse pushes the package away from the pad (and the pad back, equal and
opposite). While attached, the package's mass acts on the arm and the vehicle through pymunk.

Imports the standard library and pymunk; must not import the interpreter, the runner, the
adapters, the CLI or cv2.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import pymunk

__all__ = ["GripperConfig", "MagneticGripper", "MatingPlate", "MAX_TOLERANCE_M"]

MAX_TOLERANCE_M = 0.03  # the paper's mating plate takes up to 3 cm of position error
# m². The early-out's slack over the exact pressed test: (1 µm)², far above the rounding of
# the frame transforms at a few metres (~1e-15 m) and far below any contact distance.
_EARLY_OUT_MARGIN_M2 = 1e-12


@dataclass(frozen=True)
class GripperConfig:
    """The magnet, its tolerance and its failure model."""

    tolerance_m: float = 0.02  # issue 5 item 3: default 2 cm, at most MAX_TOLERANCE_M
    attach_failure_probability: float = 0.0
    pad_radius_m: float = 0.015  # the magnet's face, as a collision circle (mine)
    # How far beyond touching the pad still counts as pressed (mine: pymunk's contacts settle
    # with about a millimetre of overlap or gap, so 2 mm rides over that).
    contact_slop_m: float = 0.002
    # The polarity flip's push (mine): 0.05 N·s sends a 150 g package off at ≈ 0.33 m/s.
    release_impulse_n_s: float = 0.05
    # The magnet's holding force; inf holds whatever the arm can lift (mine).
    hold_force_n: float = math.inf
    # N*m: the moment the magnet holds the plate against turning on the pad with (the gear
    # joint's limit; default rigid). A flat pad holds a moment about F·r at most.
    hold_moment_n_m: float = math.inf
    friction: float = 0.8  # the pad on a plate (mine)
    # After a release, the plate let go of is not attached again until the pad has been clear
    # of it this long (mine): a package stuck to a wall springs back onto the pad after the
    # polarity flip's push, and a magnet that re-grabbed it would tear it off again.
    rearm_after_release_s: float = 0.2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tolerance_m) and 0.0 < self.tolerance_m <= MAX_TOLERANCE_M):
            raise ValueError(f"tolerance_m must be in (0, {MAX_TOLERANCE_M}], got "
                             f"{self.tolerance_m!r}")
        if not 0.0 <= self.attach_failure_probability <= 1.0:
            raise ValueError(f"attach_failure_probability must be in [0, 1], got "
                             f"{self.attach_failure_probability!r}")
        for name in ("pad_radius_m",):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive, got {value!r}")
        for name in ("contact_slop_m", "release_impulse_n_s", "friction",
                     "rearm_after_release_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative, got {value!r}")
        for name in ("hold_force_n", "hold_moment_n_m"):
            value = getattr(self, name)
            if math.isnan(value) or value <= 0.0:
                raise ValueError(f"{name} must be positive, got {value!r}")


@dataclass(frozen=True)
class MatingPlate:
    """A mating plate on ``body``: its centre on the body's surface and its outward normal
    (pointing away from the package, towards a gripper that lands on it), both in the body's
    local frame, and its width along the surface."""

    body: pymunk.Body
    center_local_m: tuple[float, float]
    width_m: float
    normal_local: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.width_m) and self.width_m > 0.0):
            raise ValueError(f"width_m must be positive, got {self.width_m!r}")
        if math.hypot(*self.normal_local) == 0.0:
            raise ValueError("normal_local must not be zero")

    @classmethod
    def on_top(cls, body: pymunk.Body, height_m: float, width_m: float) -> MatingPlate:
        """A plate centred on the top face of a box of ``height_m`` centred on ``body``."""
        return cls(body, (0.0, height_m / 2), width_m, (0.0, 1.0))

    def offsets_m(self, point_world: pymunk.Vec2d) -> tuple[float, float]:
        """(along, across): ``point_world`` relative to the plate's centre, along the plate
        and along its outward normal."""
        local = self.body.world_to_local(point_world)
        nx, ny = self.normal_local
        norm = math.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        dx, dy = local.x - self.center_local_m[0], local.y - self.center_local_m[1]
        across = dx * nx + dy * ny
        along = dx * ny - dy * nx  # the tangent is the normal turned clockwise
        return along, across

    def normal_world(self) -> pymunk.Vec2d:
        return pymunk.Vec2d(*self.normal_local).normalized().rotated(self.body.angle)


class MagneticGripper:
    """A magnet pad on ``body`` at ``tip_local_m`` (for the arm: ``arm.end_effector_body``
    and ``arm.end_effector_local_m``). Call :meth:`update` after every physics step."""

    def __init__(self, space: pymunk.Space, body: pymunk.Body, tip_local_m: tuple[float, float],
                 config: GripperConfig | None = None, *, seed: int = 0) -> None:
        self.config = config if config is not None else GripperConfig()
        self.space = space
        self.body = body
        self.tip_local_m = (float(tip_local_m[0]), float(tip_local_m[1]))
        self.seed = int(seed)
        self._rng = random.Random(self.seed)
        self.pad = pymunk.Circle(body, self.config.pad_radius_m, self.tip_local_m)
        self.pad.friction = self.config.friction
        others = [s for s in body.shapes if s is not self.pad]
        if others:  # the pad collides with what the body's own shapes collide with
            self.pad.filter = others[0].filter
        space.add(self.pad)
        self.plates: list[MatingPlate] = []
        self._switch = False
        self._pressed_plate: MatingPlate | None = None
        self._armed_for_attempt = True  # a new landing (switch rising) is a new attempt
        self._joints: tuple[pymunk.Constraint, ...] = ()
        self._attached: MatingPlate | None = None
        # id(plate) -> (plate, config, centre x, centre y, early-out bound²) of the plates on
        # sleeping bodies (see _pressed_on)
        self._resting: dict[int, tuple[MatingPlate, GripperConfig, float, float, float]] = {}
        self.attach_attempts = 0
        self.attach_failures = 0
        self._released: MatingPlate | None = None  # let go of, in the hold-off after release
        self._released_clear_s = 0.0

    def add_plate(self, plate: MatingPlate) -> None:
        self.plates.append(plate)

    # ------------------------------------------------------------------ read-out

    def tip_world_m(self) -> tuple[float, float]:
        p = self.body.local_to_world(self.tip_local_m)
        return float(p.x), float(p.y)

    @property
    def switch_pressed(self) -> bool:
        """The momentary switch: True while the pad is pressed on a mating plate."""
        return self._switch

    @property
    def attached(self) -> bool:
        return self._attached is not None

    @property
    def attached_body(self) -> pymunk.Body | None:
        return self._attached.body if self._attached is not None else None

    # ------------------------------------------------------------------ stepping

    def _pressed_on(self) -> tuple[MatingPlate, float] | None:
        """The plate the pad is pressed on and the pad's offset along it, or None."""
        tip = self.body.local_to_world(self.tip_local_m)
        tip_x, tip_y = tip
        cfg = self.config
        slop = cfg.contact_slop_m
        reach = cfg.pad_radius_m + slop
        # Early out (this runs after every physics step, and the pad is far from every plate
        # nearly all the time): pressed means |along| <= w/2 and -slop <= across <= reach, so
        # the tip lies within hypot(w/2, reach) of the plate's centre. A tip farther than that
        # (plus a margin far above rounding) cannot pass the exact test below, so skipping it
        # changes no result; only a plate near the tip gets the frame transform.
        reach_sq = reach * reach + _EARLY_OUT_MARGIN_M2
        resting = self._resting
        for plate in self.plates:
            body = plate.body
            # A sleeping body does not move: pymunk wakes a body whose position or angle is
            # set, and a body falls asleep again only after resting for the space's
            # sleep_time_threshold, many steps in which this (called after every step) sees
            # it awake and drops its entry. So a resting package's plate centre and bound
            # are worked out once, not every step. (Only putting a body to sleep by hand,
            # body.sleep(), right after moving it by hand, between two steps, would slip by.)
            if body.is_sleeping:
                entry = resting.get(id(plate))
                if entry is None or entry[0] is not plate or entry[1] is not cfg:
                    centre = body.local_to_world(plate.center_local_m)
                    half = plate.width_m / 2
                    entry = resting[id(plate)] = (plate, cfg, centre.x, centre.y,
                                                  half * half + reach_sq)
                _, _, centre_x, centre_y, bound_sq = entry
            else:
                if resting:
                    resting.pop(id(plate), None)
                centre_x, centre_y = body.local_to_world(plate.center_local_m)
                half = plate.width_m / 2
                bound_sq = half * half + reach_sq
            dx, dy = tip_x - centre_x, tip_y - centre_y
            if dx * dx + dy * dy > bound_sq:
                continue
            along, across = plate.offsets_m(tip)
            if abs(along) <= plate.width_m / 2 and -slop <= across <= reach:
                return plate, along
        return None

    def update(self) -> None:
        """Read the switch and attach on a new landing within the tolerance (after a step)."""
        if self._attached is not None:
            self._switch = True  # the package is held against the pad
            return
        found = self._pressed_on()
        self._switch = found is not None
        if found is None:
            self._armed_for_attempt = True
            self._pressed_plate = None
            if self._released is not None:
                self.idle(self.space.current_time_step)
            return
        plate, along = found
        if plate is not self._pressed_plate:
            self._armed_for_attempt = True
        self._pressed_plate = plate
        if plate is self._released:  # still springing back from the release: no new grip
            self._released_clear_s = 0.0
            return
        if not self._armed_for_attempt or abs(along) > self.config.tolerance_m:
            return
        self._armed_for_attempt = False
        self.attach_attempts += 1
        if self._rng.random() < self.config.attach_failure_probability:
            self.attach_failures += 1
            return
        self._attach(plate)

    def idle(self, seconds: float) -> None:
        """The pad has been clear of every plate for ``seconds`` (a caller that skips
        :meth:`update` while the pad is far from all plates says so here): the hold-off after a
        release runs out."""
        if self._released is None:
            return
        self._released_clear_s += seconds
        if self._released_clear_s >= self.config.rearm_after_release_s:
            self._released = None

    def hold(self, plate: MatingPlate) -> None:
        """Attach ``plate`` now, where it stands (a payload the vehicle starts holding)."""
        if self._attached is not None:
            raise RuntimeError("the gripper already holds a plate")
        self._attach(plate)
        self._switch = True

    def _attach(self, plate: MatingPlate) -> None:
        tip = self.body.local_to_world(self.tip_local_m)
        pivot = pymunk.PivotJoint(self.body, plate.body, tip)
        gear = pymunk.GearJoint(self.body, plate.body, plate.body.angle - self.body.angle, 1.0)
        for joint in (pivot, gear):
            joint.collide_bodies = False
        pivot.max_force = self.config.hold_force_n
        gear.max_force = self.config.hold_moment_n_m
        self._joints = (pivot, gear)
        self.space.add(*self._joints)
        self._attached = plate

    def release(self) -> bool:
        """Flip the polarity: remove the joints and push the package away from the pad along
        the plate's inward normal (the pad gets the opposite impulse). Returns whether a
        package was attached. The gripper attaches again only after a new landing."""
        plate = self._let_go()
        if plate is None:
            return False
        tip = self.body.local_to_world(self.tip_local_m)
        impulse = -plate.normal_world() * self.config.release_impulse_n_s
        plate.body.apply_impulse_at_world_point(impulse, tip)
        self.body.apply_impulse_at_world_point(-impulse, tip)
        return True

    def drop(self) -> bool:
        """The magnet lets go without a push (a fault: the hold is lost): the package falls
        under its own weight. Returns whether one was attached; re-arming is as after a
        release."""
        return self._let_go() is not None

    def _let_go(self) -> MatingPlate | None:
        plate = self._attached
        if plate is None:
            return None
        self.space.remove(*self._joints)
        self._joints = ()
        self._attached = None
        self._armed_for_attempt = False
        self._pressed_plate = plate
        self._released, self._released_clear_s = plate, 0.0
        return plate
