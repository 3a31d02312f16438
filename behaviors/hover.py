"""``hover``: hold a position (the current one, or a given one flown to first).

On start the behavior takes the hold point: the vehicle's position, with any of ``x``, ``y``,
``z`` given replacing its coordinate, and the heading ``yaw`` or the current one. It flies a
degree-9 reference there (a reference of zero length when nothing is given, which is a plain
hold) with ``controller``, then holds it. With ``duration`` it ends with ``done`` that long
after the start; without one it runs until the mission leaves the state (``can_block``: the
state needs another way out). ``diverged`` when it strays more than ``max_error`` from the
reference.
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
from missionlang_behaviors._flight import (
    FLIGHT_READS,
    OBSERVED_READS,
    ReferenceFlight,
    controller_param,
    flight_publishes,
    max_error_param,
    min_duration_param,
    position,
    prepare_flight,
    reference_to,
    speed_param,
    target_of,
)


def _axis_doc(axis: str) -> str:
    return f"Hold {axis} in the world frame; absent: the {axis} at the start"


class Hover(Behavior):
    """Hold the current or a given position; ``done`` after ``duration`` if one is given."""

    name = "hover"
    summary = ("Hold the current or a given position with the acceleration controller or the "
               "MPC; 'done' after 'duration' if given.")
    params_schema = params_object({
        "x": quantity_param("m", _axis_doc("x")),
        "y": quantity_param("m", _axis_doc("y")),
        "z": quantity_param("m", _axis_doc("z")),
        "yaw": quantity_param("rad", "Heading to hold; absent: the heading at the start",
                              minimum=-2 * math.pi, maximum=2 * math.pi),
        "duration": quantity_param("s", "How long to hover before 'done'; absent: until the "
                                   "mission leaves the state", minimum=0.0),
        "controller": controller_param(),
        "speed": speed_param("Average speed of the reference to a given hold point", 0.3),
        "min_duration": min_duration_param(2.0),
        "max_error": max_error_param(0.5),
    })
    success_outcomes = ("done",)
    failure_outcomes = ("diverged",)
    reads = (*FLIGHT_READS, *OBSERVED_READS)
    publishes = flight_publishes("hover")
    can_block = True
    needs = {"sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    @classmethod
    def blocks(cls, params: Mapping[str, Any]) -> bool:
        return "duration" not in params  # with a duration it ends by itself

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._until_s: float | None = None
        self._max_error_m = 0.5

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        here = position(ctx.signals)
        yaw = float(ctx.signals["pose.yaw"])
        hold = target_of(params, here, here, relative=False)
        reference = reference_to(here, yaw, hold, float(params.get("yaw", yaw)),
                                 float(params["speed"]), float(params["min_duration"]))
        self._flight.begin(t, reference, str(params["controller"]), ctx.signals)
        self._until_s = t + float(params["duration"]) if "duration" in params else None
        self._max_error_m = float(params["max_error"])

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        commands = self._flight.command(t, ctx.signals)
        status: Status | str = Status.RUNNING
        if self._flight.error_m > self._max_error_m or self._flight.overwhelmed:
            status = "diverged"
        elif self._until_s is not None and t >= self._until_s:
            status = "done"
        return StepResult(status, commands, self._flight.estimates())
