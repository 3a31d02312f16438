"""``goto``: fly a degree-9 reference from where the vehicle is to a target pose.

The reference is the original's rest-to-rest polynomial (aa §6.6) over x, y, z and yaw, of
duration max(distance / speed, min_duration); the acceleration-based controller or the MPC
flies it (``controller``), sending ``rpyt`` to the autopilot every tick (behaviors/_flight.py).
``reached`` once the reference has ended and the vehicle is within ``tolerance`` of the target
and slower than ``velocity_tolerance``; ``diverged`` when it strays more than ``max_error`` from
the reference, or has not settled ``settle_timeout`` after the reference ended.

After ``reached`` the last command holds until the next state commands something: follow it
with ``hover`` (or another flight behavior), not with a state that commands nothing.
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
    Leg,
    ReferenceFlight,
    flight_publishes,
    leg_params,
    position,
    prepare_flight,
    reference_to,
    target_of,
)


def _axis_doc(axis: str) -> str:
    return (f"Target {axis} in the world frame, or an offset from the start when relative is "
            f"true; absent: stay at the current {axis}")


class Goto(Behavior):
    """Fly to a pose along a degree-9 reference with the acceleration controller or the MPC."""

    name = "goto"
    summary = ("Fly a degree-9 reference to a target pose with the acceleration controller or "
               "the MPC; 'reached' when there and still.")
    params_schema = params_object({
        "x": quantity_param("m", _axis_doc("x")),
        "y": quantity_param("m", _axis_doc("y")),
        "z": quantity_param("m", _axis_doc("z")),
        "yaw": quantity_param("rad", "Target heading in the world frame (also when relative "
                              "is true); absent: keep the current heading",
                              minimum=-2 * math.pi, maximum=2 * math.pi),
        "relative": {"description": "Whether x, y and z are offsets from the position at the "
                     "start instead of world coordinates", "type": "boolean", "default": False},
        **leg_params(),
    })
    success_outcomes = ("reached",)
    failure_outcomes = ("diverged",)
    reads = (*FLIGHT_READS, *OBSERVED_READS)
    publishes = flight_publishes("goto")
    can_block = False
    needs = {"sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._leg: Leg | None = None

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        here = position(ctx.signals)
        yaw = float(ctx.signals["pose.yaw"])
        self._leg = leg = Leg.from_params(params)
        target = target_of(params, here, here, bool(params["relative"]))
        reference = reference_to(here, yaw, target, float(params.get("yaw", yaw)),
                                 leg.speed_m_s, leg.min_duration_s)
        self._flight.begin(t, reference, str(params["controller"]), ctx.signals)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        assert self._leg is not None, "step() before start()"
        commands = self._flight.command(t, ctx.signals)
        outcome = self._flight.judge(t, ctx.signals, self._leg)
        return StepResult(Status.RUNNING if outcome is None else outcome, commands,
                          self._flight.estimates())
