"""Reads and writes of a pymunk body's state for the 1 kHz physics loop, one C call each, and
the space's step.

pymunk's ``Body`` properties wrap each Chipmunk getter in Python (``body.velocity`` builds a
``Vec2d`` from the C vector; assignments go through a ``__setattr__`` mix-in), which costs more
than the arithmetic of the vehicle's per-step autopilot. These functions call the same
Chipmunk functions directly on the body's C handle (:func:`handle`), so they return the same
numbers: a velocity or a vector here is Chipmunk's ``cpVect`` with ``.x`` and ``.y``.

If a pymunk release stops exposing its cffi module or the body's handle, every function falls
back to the public property, with the same results (tests/test_vehicle.py checks both ways).

:func:`space_stepper` gives ``space.step`` without pymunk's Python bookkeeping around the C
step (0.64 against 0.23 µs a call) whenever that bookkeeping has nothing to do: no collision
handler that could run Python inside the step, and nothing queued to add, remove or call
after it. Otherwise it calls ``space.step`` itself.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pymunk

__all__ = [
    "FAST",
    "apply_force_at_local_point",
    "get_angle",
    "get_angular_velocity",
    "get_torque",
    "get_velocity",
    "handle",
    "set_torque",
    "space_stepper",
]


def _public() -> tuple[Callable[..., Any], ...]:
    def handle(body: pymunk.Body) -> Any:
        return body

    def get_velocity(b: Any) -> Any:
        return b.velocity

    def get_angle(b: Any) -> float:
        return float(b.angle)

    def get_angular_velocity(b: Any) -> float:
        return float(b.angular_velocity)

    def get_torque(b: Any) -> float:
        return float(b.torque)

    def set_torque(b: Any, torque: float) -> None:
        b.torque = torque

    def apply_force_at_local_point(b: Any, force: tuple[float, float],
                                   point: tuple[float, float]) -> None:
        b.apply_force_at_local_point(force, point)

    return (handle, get_velocity, get_angle, get_angular_velocity, get_torque, set_torque,
            apply_force_at_local_point)


def _direct() -> tuple[Callable[..., Any], ...] | None:
    try:
        from pymunk._chipmunk import lib  # type: ignore[import-not-found]  # (cffi, no stubs)
    except ImportError:
        return None
    names = ("cpBodyGetVelocity", "cpBodyGetAngle", "cpBodyGetAngularVelocity",
             "cpBodyGetTorque", "cpBodySetTorque", "cpBodyApplyForceAtLocalPoint")
    if not all(hasattr(lib, n) for n in names) or not hasattr(pymunk.Body(1.0, 1.0), "_body"):
        return None

    def handle(body: pymunk.Body) -> Any:
        return body._body

    return (handle, lib.cpBodyGetVelocity, lib.cpBodyGetAngle, lib.cpBodyGetAngularVelocity,
            lib.cpBodyGetTorque, lib.cpBodySetTorque, lib.cpBodyApplyForceAtLocalPoint)


_chosen = _direct()
#: Whether the direct Chipmunk calls are in use (else the public properties).
FAST = _chosen is not None
(handle, get_velocity, get_angle, get_angular_velocity, get_torque, set_torque,
 apply_force_at_local_point) = _chosen if _chosen is not None else _public()


def space_stepper(space: pymunk.Space) -> Callable[[float], None]:
    """A function ``step(dt)`` that does what ``space.step(dt)`` does (see the module
    docstring for when it takes the shortcut)."""
    try:
        from pymunk._chipmunk import lib  # type: ignore[import-not-found]  # (cffi, no stubs)

        c_step = lib.cpSpaceStep
        handle = space._space
        pending = (space._handlers, space._add_later, space._remove_later,
                   space._post_step_callbacks, space._bodies_to_check)
        removed = space._removed_shapes
    except (ImportError, AttributeError):
        return space.step
    handlers, add_later, remove_later, post_step, to_check = pending
    slow = space.step

    def step(dt: float) -> None:
        if handlers or add_later or remove_later or post_step or to_check or space.threaded:
            slow(dt)
            return
        # As pymunk's step: locked while Chipmunk steps (so nothing is added mid-step), and
        # the shapes removed during the last step forgotten after it.
        space._locked = True
        try:
            c_step(handle, dt)
        finally:
            space._locked = False
        if removed:
            removed.clear()

    return step
