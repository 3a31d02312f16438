"""The kinematic adapter's scene: a sim world's surfaces and bodies, the gripper, the adhesive.

Built from a :class:`missionlang.sim.world.World` the way the sim builds its pymunk space, but
without a physics engine: the ground, the table top (4 cm thick), one shelf board per slot
height (2 cm thick) and the wall (20 cm thick, 3 m tall) are axis-aligned boxes in the x-z
plane; each package is a box resting on the table with a mating plate on its top face; with a
wall, the sensor payload (a 6 cm box, its plate on the face towards the vehicle) starts in the
gripper. Everything is planar (x-z), as the sim's world is.

* **Contacts** (:meth:`Scene.forces`): the gripper's pad (1.5 cm, the sim's) and whatever it
  holds push on the surfaces and resting bodies as stiff springs with damping (3000 N/m,
  120 N s/m; a press of 8 N sinks 2.7 mm), along the axis of least overlap; the sum acts on
  the vehicle (a point mass: no torque). A payload stuck to the wall and still held ties the
  pad to its bond point by the same spring in x and z.
* **Gripper** (:meth:`Scene.update`): the sim's magnet logic: the switch is pressed while
  the pad is on a plate (within the plate's width along it, and from 2 mm inside to 2 mm
  beyond touching across it); a new landing within the world's tolerance of the plate's
  centre is one attach attempt, which fails with the world's probability (``random.Random``
  of the seed, as the sim's gripper draws it). An attached body keeps its offset from the pad
  and moves with it; its mass loads the vehicle. ``release`` lets go: the plate cannot be
  attached again until the pad has been clear of it for 0.2 s; a package (or an unstuck
  payload) is put down where it is, on the highest surface under its centre (a shelf board,
  the table, the ground).
* **Adhesive**: the payload's push on the wall at or above the world's threshold for its dwell
  is one attempt (failing with its probability, its own ``random.Random`` of the seed); a
  stuck payload stays on the wall; a bond stretched beyond ``hold_force`` / 3000 N/m (5 mm
  for 15 N, the sim's break distance) breaks.

:meth:`Scene.placed` says which packages rest on their destination slot's board, within the
slot's width. Pure Python; imports nothing heavy.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from missionlang.sim.world import Slot, World

__all__ = ["Body", "Scene"]

CONTACT_STIFFNESS_N_M = 3000.0
CONTACT_DAMPING_N_S_M = 120.0
PAD_RADIUS_M = 0.015  # the sim gripper's pad (GripperConfig.pad_radius_m)
CONTACT_SLOP_M = 0.002  # GripperConfig.contact_slop_m
REARM_AFTER_RELEASE_S = 0.2  # GripperConfig.rearm_after_release_s
PAYLOAD_SIDE_M = 0.06  # the sim's sensor payload box
TABLE_TOP_THICKNESS_M = 0.04
BOARD_THICKNESS_M = 0.02
WALL_THICKNESS_M = 0.2
WALL_HEIGHT_M = 3.0
_FAR_M = 1e6  # the ground's extent
_PUT_DOWN_SLACK_M = 0.02  # a body let go this far into a surface still lands on it
_Box = tuple[float, float, float, float]  # x0, x1, z0, z1


@dataclass
class Body:
    """A package or the sensor payload: its box (centre, half sizes), its plate (centre
    offset from the body's centre, outward normal, width) and its marker."""

    name: str
    mass_kg: float
    x: float
    z: float
    half_x: float
    half_z: float
    plate_offset: tuple[float, float]
    normal: tuple[float, float]
    plate_width_m: float
    marker_id: int | None = None
    destination: int | None = None

    def box(self) -> _Box:
        return (self.x - self.half_x, self.x + self.half_x,
                self.z - self.half_z, self.z + self.half_z)

    def plate_centre(self) -> tuple[float, float]:
        return self.x + self.plate_offset[0], self.z + self.plate_offset[1]

    def top(self) -> tuple[float, float]:
        """Where its marker is printed: the centre of its top face."""
        return self.x, self.z + self.half_z


class Scene:
    """A sim world's surfaces and bodies, the gripper and the adhesive (module docstring)."""

    def __init__(self, world: World, seed: int) -> None:
        self.world = world
        ground: _Box = (-_FAR_M, _FAR_M, -_FAR_M, 0.0)
        self.statics: list[_Box] = [ground]
        self.supports: list[tuple[float, float, float]] = []  # x0, x1, top z
        if world.table is not None:
            t = world.table
            self.statics.append((t.left_m, t.right_m, t.height_m - TABLE_TOP_THICKNESS_M,
                                 t.height_m))
            self.supports.append((t.left_m, t.right_m, t.height_m))
        if world.shelf is not None:
            boards: dict[float, tuple[float, float]] = {}
            for s in world.shelf.slots:
                lo, hi = boards.get(s.z_m, (math.inf, -math.inf))
                boards[s.z_m] = (min(lo, s.x_m - s.width_m / 2), max(hi, s.x_m + s.width_m / 2))
            for z, (lo, hi) in sorted(boards.items()):
                self.statics.append((lo, hi, z - BOARD_THICKNESS_M, z))
                self.supports.append((lo, hi, z))
        self.wall: _Box | None = None
        if world.wall is not None:
            x = world.wall.x_m
            self.wall = (x, x + WALL_THICKNESS_M, 0.0, WALL_HEIGHT_M)
            self.statics.append(self.wall)
        base_z = world.table.height_m if world.table is not None else 0.0
        self.packages = [Body(p.name, p.mass_kg, p.x_m, base_z + p.height_m / 2,
                              p.length_m / 2, p.height_m / 2, (0.0, p.height_m / 2), (0.0, 1.0),
                              p.mating_plate.width_m, p.marker_id, p.destination)
                         for p in world.packages]
        self.payload: Body | None = None
        gripper = world.vehicle.gripper
        self.tolerance_m = gripper.tolerance_m
        self.attach_failure_probability = world.faults.attach_failure_probability
        self._gripper_rng = random.Random(seed)
        self._adhesion_rng = random.Random(seed)
        self.held: Body | None = None
        self._held_offset = (0.0, 0.0)
        self.switch = False
        self._pressed: Body | None = None
        self._armed_for_attempt = True
        self._released: Body | None = None
        self._released_clear_s = 0.0
        self.attach_attempts = self.attach_failures = 0
        # the adhesive
        self.bond: tuple[float, float] | None = None  # where the stuck payload is held
        self.wall_force_n = 0.0  # the payload's push on the wall in the last sub-step
        self._pressed_s = 0.0
        self._attempted = False
        self.adhesion_attempts = self.adhesion_failures = 0
        self.broken = False

    def start_holding_payload(self, tip: tuple[float, float]) -> None:
        """The sensor payload in the magnet's hold at the pad (a world with a wall), its plate
        (the face towards -x) on the pad, as the sim's vehicle starts."""
        assert self.world.wall is not None
        side = PAYLOAD_SIDE_M
        half = side / 2
        self.payload = Body("payload", self.world.wall.payload.mass_kg,
                            tip[0] + PAD_RADIUS_M + half, tip[1], half, half, (-half, 0.0),
                            (-1.0, 0.0), side)
        self._attach(self.payload, tip)
        self.switch = True

    # ------------------------------------------------------------------ read-out
    @property
    def carried_kg(self) -> float:
        return self.held.mass_kg if self.held is not None else 0.0

    def bodies(self) -> list[Body]:
        return self.packages + ([self.payload] if self.payload is not None else [])

    def placed(self) -> dict[str, bool]:
        """Each package's name: whether it rests on its destination slot's board, its centre
        within the slot's width."""
        out = {}
        for b in self.packages:
            slot = self._slot(b.destination)
            out[b.name] = (b is not self.held and slot is not None
                           and abs(b.z - b.half_z - slot.z_m) < 1e-9
                           and abs(b.x - slot.x_m) <= slot.width_m / 2)
        return out

    def _slot(self, marker_id: int | None) -> Slot | None:
        if self.world.shelf is None or marker_id is None:
            return None
        for s in self.world.shelf.slots:
            if s.marker_id == marker_id:
                return s
        return None

    # ------------------------------------------------------------------ contacts
    def near(self, tip: tuple[float, float], reach: float) -> bool:
        """Whether the pad, or what it holds, could touch a surface, a body or a plate within
        ``reach`` (m) of where it is. Farther, every contact and switch check would find
        nothing, so the caller may skip them (and call :meth:`far`)."""
        if self.bond is not None and self.held is self.payload:
            return True  # tied to the wall
        tx, tz = tip
        r = PAD_RADIUS_M
        x0, x1, z0, z1 = tx - r, tx + r, tz - r, tz + r
        held = self.held
        if held is not None:
            hx, hz = tx + self._held_offset[0], tz + self._held_offset[1]
            x0, x1 = min(x0, hx - held.half_x), max(x1, hx + held.half_x)
            z0, z1 = min(z0, hz - held.half_z), max(z1, hz + held.half_z)
        boxes = self.statics + [b.box() for b in self.bodies() if b is not held]
        for ox0, ox1, oz0, oz1 in boxes:
            if ox0 - x1 <= reach and x0 - ox1 <= reach and oz0 - z1 <= reach \
                    and z0 - oz1 <= reach:
                return True
        return False

    def far(self, tip: tuple[float, float], seconds: float) -> None:
        """``seconds`` passed far from everything (see :meth:`near`): what is held follows the
        pad, the switch is open, the hold-off after a release runs on."""
        self.wall_force_n = 0.0
        if self.held is not None:
            self.update(tip, seconds)
            return
        self.switch = False
        self._armed_for_attempt = True
        self._pressed = None
        self.idle(seconds)
        if self.payload is not None and self.bond is None:
            self._pressed_s = 0.0
            self._attempted = False

    def forces(self, tip: tuple[float, float], vx: float, vz: float) -> tuple[float, float]:
        """The contact forces (N, x and z) on the vehicle with the pad at ``tip`` moving at
        (vx, vz); sets :attr:`wall_force_n`, the payload's push on the wall."""
        tx, tz = tip
        r = PAD_RADIUS_M
        pad = (tx - r, tx + r, tz - r, tz + r)
        fx = fz = 0.0
        for box in self.statics:
            gx, gz = _push(pad, box, vx, vz)
            fx += gx
            fz += gz
        held = self.held
        for b in self.bodies():
            if b is not held:
                gx, gz = _push(pad, b.box(), vx, vz)
                fx += gx
                fz += gz
        self.wall_force_n = 0.0
        if held is not None:
            hb = (tx + self._held_offset[0] - held.half_x, tx + self._held_offset[0]
                  + held.half_x, tz + self._held_offset[1] - held.half_z,
                  tz + self._held_offset[1] + held.half_z)
            for box in self.statics:
                gx, gz = _push(hb, box, vx, vz)
                fx += gx
                fz += gz
                if box is self.wall and held is self.payload:
                    self.wall_force_n = math.hypot(gx, gz)
            if held is self.payload and self.bond is not None:
                sx = tx + self._held_offset[0] - self.bond[0]
                sz = tz + self._held_offset[1] - self.bond[1]
                fx -= CONTACT_STIFFNESS_N_M * sx + CONTACT_DAMPING_N_S_M * vx
                fz -= CONTACT_STIFFNESS_N_M * sz + CONTACT_DAMPING_N_S_M * vz
        return fx, fz

    # ------------------------------------------------------------------ stepping
    def update(self, tip: tuple[float, float], h: float) -> None:
        """After a sub-step with the pad now at ``tip``: the held body follows it, the
        switch is read, a new landing attaches, the adhesive's dwell advances."""
        held = self.held
        if held is not None:
            held.x = tip[0] + self._held_offset[0]
            held.z = tip[1] + self._held_offset[1]
            self.switch = True
        else:
            self._read_switch(tip, h)
        if self.payload is not None:
            self._adhesive(h)

    def idle(self, seconds: float) -> None:
        """Nothing moved for ``seconds`` (the adapter skipped the sub-steps): the hold-off
        after a release runs on while the pad is clear."""
        if self.held is None and not self.switch and self._released is not None:
            self._released_clear_s += seconds
            if self._released_clear_s >= REARM_AFTER_RELEASE_S:
                self._released = None

    def _read_switch(self, tip: tuple[float, float], h: float) -> None:
        found = self._pressed_on(tip)
        self.switch = found is not None
        if found is None:
            self._armed_for_attempt = True
            self._pressed = None
            if self._released is not None:
                self._released_clear_s += h
                if self._released_clear_s >= REARM_AFTER_RELEASE_S:
                    self._released = None
            return
        body, along = found
        if body is not self._pressed:
            self._armed_for_attempt = True
        self._pressed = body
        if body is self._released:  # still clearing the release: no new grip
            self._released_clear_s = 0.0
            return
        if not self._armed_for_attempt or abs(along) > self.tolerance_m:
            return
        self._armed_for_attempt = False
        self.attach_attempts += 1
        if self._gripper_rng.random() < self.attach_failure_probability:
            self.attach_failures += 1
            return
        self._attach(body, tip)

    def _pressed_on(self, tip: tuple[float, float]) -> tuple[Body, float] | None:
        """The body whose plate the pad is pressed on, and the pad's offset along it."""
        tx, tz = tip
        reach = PAD_RADIUS_M + CONTACT_SLOP_M
        for b in self.bodies():
            cx, cz = b.plate_centre()
            dx, dz = tx - cx, tz - cz
            half = b.plate_width_m / 2
            if dx * dx + dz * dz > half * half + reach * reach + 1e-12:
                continue
            nx, nz = b.normal
            across = dx * nx + dz * nz
            along = dx * nz - dz * nx  # the normal turned clockwise
            if abs(along) <= half and -CONTACT_SLOP_M <= across <= reach:
                return b, along
        return None

    def _attach(self, body: Body, tip: tuple[float, float]) -> None:
        self.held = body
        self._held_offset = (body.x - tip[0], body.z - tip[1])

    def release(self) -> bool:
        """The magnet lets go (``gripper: release``); whether it held something."""
        body = self.held
        if body is None:
            return False
        self.held = None
        self._armed_for_attempt = False
        self._pressed = body
        self._released, self._released_clear_s = body, 0.0
        if not (body is self.payload and self.bond is not None):
            self._put_down(body)
        return True

    def _put_down(self, body: Body) -> None:
        bottom = body.z - body.half_z
        top = 0.0
        for x0, x1, z in self.supports:
            if x0 <= body.x <= x1 and z <= bottom + _PUT_DOWN_SLACK_M and z > top:
                top = z
        body.z = top + body.half_z

    def _adhesive(self, h: float) -> None:
        wall = self.world.wall
        assert wall is not None and self.payload is not None
        pay = wall.payload
        if self.bond is not None:
            if self.held is self.payload:
                p = self.payload
                stretch = math.hypot(p.x - self.bond[0], p.z - self.bond[1])
                if stretch * CONTACT_STIFFNESS_N_M > pay.hold_force_n:
                    self.bond = None
                    self.broken = True
            return
        if self.wall_force_n >= pay.force_threshold_n:
            self._pressed_s += h
        else:
            self._pressed_s = 0.0
            self._attempted = False
            return
        if self._attempted or self._pressed_s < pay.dwell_time_s - 1e-9:
            return
        self._attempted = True
        self.adhesion_attempts += 1
        if self._adhesion_rng.random() < pay.failure_probability:
            self.adhesion_failures += 1
            return
        self.bond = (self.payload.x, self.payload.z)
        self.broken = False


def _push(probe: _Box, obstacle: _Box, vx: float, vz: float) -> tuple[float, float]:
    """The spring-damper force (N) on ``probe`` overlapping ``obstacle``, out along the axis
    of least overlap (the damping resists only the approach; it never pulls)."""
    px0, px1, pz0, pz1 = probe
    ox0, ox1, oz0, oz1 = obstacle
    dx = (px1 if px1 < ox1 else ox1) - (px0 if px0 > ox0 else ox0)
    if dx <= 0.0:
        return 0.0, 0.0
    dz = (pz1 if pz1 < oz1 else oz1) - (pz0 if pz0 > oz0 else oz0)
    if dz <= 0.0:
        return 0.0, 0.0
    if dx < dz:
        n = 1.0 if px0 + px1 > ox0 + ox1 else -1.0
        f = CONTACT_STIFFNESS_N_M * dx - CONTACT_DAMPING_N_S_M * vx * n
        return (n * f, 0.0) if f > 0.0 else (0.0, 0.0)
    n = 1.0 if pz0 + pz1 > oz0 + oz1 else -1.0
    f = CONTACT_STIFFNESS_N_M * dz - CONTACT_DAMPING_N_S_M * vz * n
    return (0.0, n * f) if f > 0.0 else (0.0, 0.0)
