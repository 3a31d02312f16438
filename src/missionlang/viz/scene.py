"""A drawable snapshot of the ``sim`` adapter's planar world, in metres.

Owns :class:`Scene` (plain frozen data: the static surfaces, the packages, the vehicle's pose,
the arm's joints, the gripper and the sensor payload, all in world x-z, z up) and
:func:`capture`, which builds one from a :class:`~missionlang.adapters.sim.SimAdapter` by
reading only its public attributes (the pymunk bodies' poses, the world model, the vehicle and
arm configurations). A scene knows nothing about pixels: :mod:`missionlang.viz.video` draws it.

``bounds_m`` is the world's extent (the table, the shelf, the wall, the packages and the
vehicle's start pose with its arm's reach), the same for every capture of one adapter, so a
view fitted to it does not move during a run.

Imports the standard library only (the adapter's class lazily, in :func:`capturable`); must not
import the interpreter, the runner, the CLI, cv2 or matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from missionlang.adapters.sim import SimAdapter

__all__ = ["Box", "PackageShape", "Scene", "SlotShape", "WallShape", "capturable", "capture"]

Point = tuple[float, float]  # (x, z) in m, world frame, z up

# Drawing sizes of surfaces the World does not size (they mirror the sim's own: 4 cm table
# top, 2 cm shelf boards, slot labels 8 cm above a board).
TABLE_TOP_THICKNESS_M = 0.04
BOARD_THICKNESS_M = 0.02
SLOT_LABEL_HEIGHT_M = 0.08
# Room around the world's things in the bounds (mine): the vehicle flies above and beside them.
_MARGIN_X_M = 0.3
_MARGIN_TOP_M = 0.4
_GROUND_MARGIN_M = 0.08  # a strip of ground under z = 0
_MIN_TOP_M = 2.0  # room to fly in, for a world that starts on the ground with low furniture


@dataclass(frozen=True)
class Box:
    """A rectangle ``size_m`` (along its own x, along its own z) centred on ``center_m``,
    turned counterclockwise by ``angle_rad`` (a pymunk body's angle)."""

    center_m: Point
    size_m: Point
    angle_rad: float = 0.0

    def corners_m(self) -> tuple[Point, Point, Point, Point]:
        """The corners, counterclockwise from the bottom-left one in the box's frame."""
        hx, hz = self.size_m[0] / 2, self.size_m[1] / 2
        return (self.at(-hx, -hz), self.at(hx, -hz), self.at(hx, hz), self.at(-hx, hz))

    def at(self, dx_m: float, dz_m: float) -> Point:
        """The point ``(dx_m, dz_m)`` from the centre in the box's own frame, in the world."""
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        return (self.center_m[0] + c * dx_m - s * dz_m, self.center_m[1] + s * dx_m + c * dz_m)


@dataclass(frozen=True)
class PackageShape:
    name: str
    marker_id: int
    box: Box
    attached: bool  # held by the gripper


@dataclass(frozen=True)
class SlotShape:
    """A shelf slot: its centre on the board's top face, its width and its marker."""

    marker_id: int
    x_m: float
    z_m: float
    width_m: float


@dataclass(frozen=True)
class WallShape:
    """The wall's face at ``x_m`` and its region of interest."""

    x_m: float
    roi_m: tuple[float, float]  # (z_min, z_max)


@dataclass(frozen=True)
class Scene:
    """Everything a frame shows, in metres (world x-z, z up)."""

    world_name: str
    bounds_m: tuple[float, float, float, float]  # x_min, x_max, z_min, z_max
    table: Box | None
    table_legs: tuple[tuple[Point, Point], ...]
    shelf_boards: tuple[Box, ...]
    slots: tuple[SlotShape, ...]
    wall: WallShape | None
    packages: tuple[PackageShape, ...]
    vehicle: Box  # the body's collision box, turned by the body's angle
    landing_gear: tuple[tuple[Point, Point], ...]  # each leg, top to foot
    arm: tuple[Point, Point, Point]  # shoulder, elbow, end effector
    gripper_pad_radius_m: float
    gripper_engaged: bool  # the momentary switch
    payload: tuple[Point, ...] | None  # the adhesive sensor payload's outline


def capturable(adapter_type: type) -> bool:
    """Whether :func:`capture` can draw adapters of this class (the ``sim`` adapter and its
    subclasses)."""
    from missionlang.adapters.sim import SimAdapter

    return issubclass(adapter_type, SimAdapter)


def capture(adapter: SimAdapter) -> Scene:
    """The scene as ``adapter``'s bodies stand now."""
    w = adapter.world_model
    table = legs = None
    if w.table is not None:
        t = w.table
        top = t.height_m - TABLE_TOP_THICKNESS_M
        table = Box((t.x_m, t.height_m - TABLE_TOP_THICKNESS_M / 2),
                    (t.length_m, TABLE_TOP_THICKNESS_M))
        inset = min(0.05, t.length_m / 4)
        legs = (((t.left_m + inset, top), (t.left_m + inset, 0.0)),
                ((t.right_m - inset, top), (t.right_m - inset, 0.0)))
    slots: tuple[SlotShape, ...] = ()
    boards: list[Box] = []
    if w.shelf is not None:
        slots = tuple(SlotShape(s.marker_id, s.x_m, s.z_m, s.width_m) for s in w.shelf.slots)
        spans: dict[float, tuple[float, float]] = {}
        for s in slots:  # one board per height, as wide as its slots (as the sim builds it)
            lo, hi = spans.get(s.z_m, (math.inf, -math.inf))
            spans[s.z_m] = (min(lo, s.x_m - s.width_m / 2), max(hi, s.x_m + s.width_m / 2))
        boards = [Box(((lo + hi) / 2, z - BOARD_THICKNESS_M / 2), (hi - lo, BOARD_THICKNESS_M))
                  for z, (lo, hi) in sorted(spans.items())]
    wall = None
    if w.wall is not None:
        wall = WallShape(w.wall.x_m, (w.wall.roi.z_min_m, w.wall.roi.z_max_m))
    held = adapter.gripper.attached_body
    packages = tuple(
        PackageShape(p.name, p.marker_id,
                     Box((body.position.x, body.position.y), (p.length_m, p.height_m),
                         body.angle),
                     body is held)
        for p, body in zip(w.packages, adapter.package_bodies, strict=True))
    body = adapter.vehicle.body
    size = adapter.vehicle.config.size_m
    vehicle = Box((body.position.x, body.position.y), (size[0], size[1]), body.angle)
    gear = tuple(((a.x, a.y), (b.x, b.y)) for a, b in (
        (body.local_to_world(leg.a), body.local_to_world(leg.b))
        for leg in getattr(adapter, "landing_gear", ())))
    arm = adapter.arm
    shoulder = arm.link1.local_to_world((-arm.l1_m / 2, 0.0))
    elbow = arm.link1.local_to_world((arm.l1_m / 2, 0.0))
    return Scene(
        world_name=w.name,
        bounds_m=_bounds(adapter, table, boards, slots, wall),
        table=table,
        table_legs=legs or (),
        shelf_boards=tuple(boards),
        slots=slots,
        wall=wall,
        packages=packages,
        vehicle=vehicle,
        landing_gear=gear,
        arm=((shoulder.x, shoulder.y), (elbow.x, elbow.y), adapter.gripper.tip_world_m()),
        gripper_pad_radius_m=adapter.gripper.config.pad_radius_m,
        gripper_engaged=adapter.gripper.switch_pressed,
        payload=_outline(getattr(adapter, "payload_body", None)),
    )


def _bounds(adapter: SimAdapter, table: Box | None, boards: list[Box],
            slots: tuple[SlotShape, ...], wall: WallShape | None
            ) -> tuple[float, float, float, float]:
    """The world's extent: its surfaces, the packages where the world file puts them and the
    vehicle at its start pose, plus a margin (and at least ``_MIN_TOP_M`` of height)."""
    w = adapter.world_model
    half_width, half_height = (v / 2 for v in adapter.vehicle.config.size_m)
    xs = [w.start.x_m - half_width, w.start.x_m + half_width]
    zs = [w.start.z_m + half_height, 0.0]
    for box in ([table] if table is not None else []) + boards:
        xs += [box.center_m[0] - box.size_m[0] / 2, box.center_m[0] + box.size_m[0] / 2]
    for s in slots:
        zs.append(s.z_m + SLOT_LABEL_HEIGHT_M + 0.1)
    base_z = w.table.height_m if w.table is not None else 0.0
    for p in w.packages:  # where the world file puts them, not where they are now
        xs += [p.x_m - p.length_m / 2, p.x_m + p.length_m / 2]
        zs.append(base_z + p.height_m)
    if wall is not None:
        xs.append(wall.x_m + 0.1)
        zs.append(wall.roi_m[1])
    return (min(xs) - _MARGIN_X_M, max(xs) + _MARGIN_X_M, -_GROUND_MARGIN_M,
            max(max(zs) + _MARGIN_TOP_M, _MIN_TOP_M))


def _outline(body: Any) -> tuple[Point, ...] | None:
    """The world outline of a pymunk body's first polygon shape (its bounding box for other
    shapes), or ``None`` without a body."""
    if body is None:
        return None
    for shape in body.shapes:
        if hasattr(shape, "get_vertices"):
            return tuple((float(v.x), float(v.y))
                         for v in (body.local_to_world(p) for p in shape.get_vertices()))
    bbs = [shape.cache_bb() for shape in body.shapes]
    if not bbs:
        return None
    left, bottom = min(b.left for b in bbs), min(b.bottom for b in bbs)
    right, top = max(b.right for b in bbs), max(b.top for b in bbs)
    return ((left, bottom), (right, bottom), (right, top), (left, top))
