"""``retreat``: back off from the surface to a safe distance.

The goal is ``distance`` out from the surface ``track_roi`` published, along its normal, at the
current height (or ``z``); without a tracked surface, ``distance`` back against the heading
from where the vehicle is. It is flown as a degree-9 reference with ``controller`` (the flight
behaviors' :class:`ReferenceFlight`): ``done`` when the vehicle is within ``tolerance`` of the
goal and slow, ``diverged`` when it strays more than ``max_error`` from the reference or has
not settled ``settle_timeout`` after its end.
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
    Leg,
    ReferenceFlight,
    flight_publishes,
    leg_params,
    position,
    prepare_flight,
    reference_to,
)
from missionlang_behaviors._manipulation import surface_direction

_LEG = leg_params()
_LEG["min_duration"] = {**_LEG["min_duration"], "default": 2.0}


class Retreat(Behavior):
    """Back off to ``distance`` from the surface; ``done``, ``diverged``."""

    name = "retreat"
    summary = ("Back off along the tracked surface's normal (or against the heading) to a "
               "safe distance; 'done'.")
    params_schema = params_object({
        "distance": quantity_param("m", "Distance from the surface (or, without one, how far "
                                   "back) to retreat to", default=0.8, exclusive_minimum=0.0,
                                   maximum=20.0),
        "z": quantity_param("m", "Height of the goal; absent: the current height",
                            minimum=0.0, maximum=100.0),
        **_LEG,
    })
    success_outcomes = ("done",)
    failure_outcomes = ("diverged",)
    reads = (*FLIGHT_READS, "roi.x", "roi.y", "roi.normal_x", "roi.normal_y")
    publishes = flight_publishes("retreat")
    can_block = False
    needs = {"sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight()
        self._leg: Leg | None = None

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        signals = ctx.signals
        here = position(signals)
        yaw = float(signals["pose.yaw"])
        distance = float(params["distance"])
        z = float(params["z"]) if "z" in params else here[2]
        into = surface_direction(signals)
        if into is not None:
            # From the surface point nearest the vehicle's line of approach: the region's
            # centroid, moved out along the normal (-into).
            x0, y0 = float(signals["roi.x"]), float(signals["roi.y"])
            goal = (x0 - into[0] * distance, y0 - into[1] * distance, z)
        else:
            goal = (here[0] - math.cos(yaw) * distance, here[1] - math.sin(yaw) * distance, z)
        self._leg = Leg.from_params(params)
        self._flight = ReferenceFlight()
        self._flight.begin(t, reference_to(here, yaw, goal, yaw, self._leg.speed_m_s,
                                           self._leg.min_duration_s),
                           str(params["controller"]), signals)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        assert self._leg is not None
        commands = self._flight.command(t, ctx.signals)
        outcome = self._flight.judge(t, ctx.signals, self._leg)
        status: Status | str = Status.RUNNING if outcome is None else (
            "done" if outcome == "reached" else "diverged")
        return StepResult(status, commands, self._flight.estimates())
