"""``waypoints``: fly a sequence of points, each leg as ``goto`` flies one.

Each point is a mapping with any of ``x``, ``y``, ``z`` (quantities; an absent axis keeps the
previous point's value) and ``yaw``. With ``relative: true`` the coordinates are offsets from
the previous point (the first from the position at the start), the way the original's
waypoint states add each waypoint to the current position (aa §4.4); the yaw is always
absolute, as there. Each leg is a degree-9 reference from the previous point (the first from
the current pose) flown with ``controller``; the next leg starts when the vehicle is within
``tolerance`` and slow (the original's "Completed" of the reference connector), and
``reached`` comes after the last. ``diverged`` as in ``goto``, for any leg.

The last command holds after ``reached``: follow it with ``hover`` or another flight behavior.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    params_object,
    quantity_param,
)
from missionlang.units import UnitError, convert, parse_unit
from missionlang_behaviors._flight import (
    FLIGHT_READS,
    OBSERVED_READS,
    Leg,
    ReferenceFlight,
    flight_publishes,
    leg_params,
    position,
    prepare_flight,
    reference_to,
    target_of,
)

_NUMBER = r"[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?"


def _coordinate(unit: str, units: str, doc: str, **bounds: float) -> dict[str, Any]:
    """A quantity inside a point. The compiler converts and checks only top-level quantity
    params, so the schema itself admits only ``units`` here (a point's ``x: 5 s`` is then a
    compile error too); :func:`_si` converts at start."""
    schema = quantity_param(unit, doc, **bounds)
    schema["anyOf"][1]["pattern"] = rf"^\s*{_NUMBER}\s*({units})\s*$"
    return schema


_POINT = params_object({
    "x": _coordinate("m", "m|cm|mm|km", "x of the point (an offset when relative); absent: "
                     "unchanged"),
    "y": _coordinate("m", "m|cm|mm|km", "y of the point (an offset when relative); absent: "
                     "unchanged"),
    "z": _coordinate("m", "m|cm|mm|km", "z of the point (an offset when relative); absent: "
                     "unchanged"),
    "yaw": _coordinate("rad", "rad|deg", "Heading at the point, always absolute; absent: "
                       "unchanged", minimum=-2 * math.pi, maximum=2 * math.pi),
})
_LENGTH, _ANGLE = parse_unit("m")[1], parse_unit("rad")[1]


def _si(value: Any, axis: str) -> float:
    """A point's coordinate in SI (the schema has already checked its form and unit)."""
    try:
        return float(convert(value, _ANGLE if axis == "yaw" else _LENGTH))
    except UnitError as exc:
        raise ValueError(f"waypoint {axis}: {exc}") from None


class Waypoints(Behavior):
    """Fly through a list of points (absolute or relative), ``reached`` after the last."""

    name = "waypoints"
    summary = ("Fly a sequence of points, relative or absolute, each leg a degree-9 reference; "
               "'reached' after the last.")
    params_schema = params_object({
        "points": {
            "description": "The points in order, each {x, y, z, yaw} (any may be left out: "
                           "it keeps the previous point's value)",
            "type": "array", "minItems": 1, "maxItems": 100, "items": _POINT,
            "examples": [[{"x": "0.5 m"}, {"z": "1.8 m"}]],
        },
        "relative": {"description": "Whether each point's x, y and z are offsets from the "
                     "previous point (the first from the start) instead of world coordinates",
                     "type": "boolean", "default": False},
        **leg_params(),
    }, required=("points",))
    success_outcomes = ("reached",)
    failure_outcomes = ("diverged",)
    reads = (*FLIGHT_READS, *OBSERVED_READS)
    publishes = flight_publishes("waypoints")
    can_block = False
    needs = {"sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._leg: Leg | None = None
        self._points: list[tuple[tuple[float, float, float], float]] = []
        self._index = 0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        here = position(ctx.signals)
        yaw = float(ctx.signals["pose.yaw"])
        relative = bool(params["relative"])
        self._leg = Leg.from_params(params)
        self._points = []
        previous, previous_yaw = here, yaw
        for raw in params["points"]:
            point = {k: _si(v, k) for k, v in raw.items()}
            target = target_of(point, previous, previous, relative)
            previous_yaw = point.get("yaw", previous_yaw)
            self._points.append((target, previous_yaw))
            previous = target
        self._index = 0
        self._flight.begin(t, self._reference(here, yaw), str(params["controller"]),
                           ctx.signals)

    def _reference(self, here: tuple[float, float, float], yaw: float) -> Any:
        assert self._leg is not None
        target, goal_yaw = self._points[self._index]
        return reference_to(here, yaw, target, goal_yaw, self._leg.speed_m_s,
                            self._leg.min_duration_s)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        assert self._leg is not None, "step() before start()"
        commands = self._flight.command(t, ctx.signals)
        outcome = self._flight.judge(t, ctx.signals, self._leg)
        if outcome == "reached" and self._index + 1 < len(self._points):
            # The next leg starts from the point just reached (the reference's end, not the
            # measured position), so the legs of a relative tour add up exactly.
            previous, previous_yaw = self._points[self._index]
            self._index += 1
            self._flight.retarget(t, self._reference(previous, previous_yaw))
            return StepResult(Status.RUNNING, commands, self._flight.estimates())
        return StepResult(Status.RUNNING if outcome is None else outcome, commands,
                          self._flight.estimates())
