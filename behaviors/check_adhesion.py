"""``check_adhesion``: pull back from the surface and see whether the payload holds.

The paper's Checking state (section VII-A, aa §4.5 SensorCheckingState): after the press, the
vehicle pulls away from the surface (``speed`` away from it, the pull limited to ``force`` /
``mass`` by the same :class:`ForceLoop` ``press`` pushes with, the press's push faded out over
``ramp`` first, so the lean turns round gently), still holding the payload. A
payload stuck to the wall holds the vehicle back: the contact-force estimate along the normal
turns positive. It is read less ``press.baseline`` (the level ``press`` measured in free
flight on its way in, when there is one): the IMU's attitude bias (0.5 deg of pitch reads as
about 0.3 N along the normal) and a steady wind would otherwise hide a stuck payload, or fake
one. ``adhered`` once it has stayed above ``threshold`` for
``hold``; ``detached`` when the vehicle has moved ``max_travel`` away (the payload came off
with it) or ``timeout`` has passed without it. The direction and height come as in ``press``
(the tracked region's normal, else ``x``, else the heading). Reset the contact-force
estimate and keep the thrust gain frozen on entry (the mission's ``estimator`` action), as the
original's checking action does.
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
from missionlang.signals import SignalSpec, SignalType
from missionlang_behaviors._flight import FLIGHT_READS
from missionlang_behaviors._manipulation import (
    SURFACE_READS,
    ForceLoop,
    contact_force,
    prepare_manipulation,
    surface_params,
    surface_setup,
)


class CheckAdhesion(Behavior):
    """Pull back; ``adhered`` when the payload holds the vehicle back, else ``detached``."""

    name = "check_adhesion"
    summary = ("Pull back from the surface with a limited force; 'adhered' when the contact "
               "force turns positive beyond a threshold, 'detached' otherwise.")
    params_schema = params_object({
        **surface_params(),
        "speed": quantity_param("m/s", "Speed of the pull away from the surface",
                                default=0.1, exclusive_minimum=0.0, maximum=1.0),
        "force": quantity_param("N", "The pull's force limit (below the payload's hold "
                                "force)", default=1.0, exclusive_minimum=0.0, maximum=50.0),
        "threshold": quantity_param("N", "Adhered when the force along the normal is above "
                                    "this", default=0.4, exclusive_minimum=0.0, maximum=50.0),
        "hold": quantity_param("s", "How long the force must stay above the threshold",
                               default=0.5, minimum=0.0, maximum=60.0),
        "ramp": quantity_param("s", "How long the press's push takes to fade out at the "
                               "start of the pull", default=1.5, minimum=0.0, maximum=30.0),
        "max_travel": quantity_param("m", "Detached once the vehicle has moved this far back",
                                     default=0.1, exclusive_minimum=0.0, maximum=5.0),
        "timeout": quantity_param("s", "Detached when it has not adhered by then",
                                  default=4.0, exclusive_minimum=0.0, maximum=600.0),
    })
    success_outcomes = ("adhered",)
    failure_outcomes = ("detached",)
    reads = (*FLIGHT_READS, *SURFACE_READS, "press.baseline")
    publishes = (SignalSpec("check.force", SignalType.FLOAT, "N",
                            "the contact-force estimate along the surface normal less "
                            "press.baseline (positive: held back)",
                            source="behavior:check_adhesion"),)
    can_block = False
    needs = {"arm_power": None, "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._loop = ForceLoop()
        self._params: Mapping[str, Any] = {}
        self._above_since: float | None = None
        self._until_s = 0.0
        self._baseline = 0.0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        self._above_since = None
        self._until_s = t + float(params["timeout"])
        baseline = ctx.signals.get("press.baseline")
        self._baseline = (float(baseline) if isinstance(baseline, (int, float))
                          and math.isfinite(baseline) else 0.0)
        direction, z = surface_setup(params, ctx.signals)
        # Start from the push the press left (the estimate along the normal, if pressing).
        pushing = max(0.0, -contact_force(ctx.signals, direction))
        self._loop = ForceLoop()
        self._loop.begin(t, ctx.signals, direction, -float(params["speed"]),
                         float(params["force"]), float(params["mass"]), z, pushing,
                         float(params["ramp"]))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        p = self._params
        force = contact_force(ctx.signals, self._loop.direction)
        commands = self._loop.command(t, ctx.signals, force)
        status: Status | str = Status.RUNNING
        force -= self._baseline
        if force > float(p["threshold"]):
            if self._above_since is None:
                self._above_since = t
            if t - self._above_since >= float(p["hold"]):
                status = "adhered"
        else:
            self._above_since = None
        if status is Status.RUNNING and (-self._loop.travelled(ctx.signals)
                                         >= float(p["max_travel"]) or t >= self._until_s):
            status = "detached"
        return StepResult(status, commands, {"check.force": force})
