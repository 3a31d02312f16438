"""``takeoff``: arm the motors if needed and climb to a height, respecting the pilot's switch.

The original's take-off ignored the RC switch (aa §4.1, §10 item 6); this one does not: while
``autopilot.sdk_mode`` is false (the pilot holds the vehicle) it commands nothing, so the
motors never spin up, and ends with ``manual`` at once, also when the pilot takes over during
the climb. Disarmed, it commands ``motors: arm`` and waits for ``autopilot.armed``
(``not_armed`` after ``arm_timeout``); armed, it flies a degree-9 reference straight up (x, y
and heading held) to z = ``height`` with the acceleration-based controller, ``done`` when
within ``tolerance`` and slower than ``velocity_tolerance``. ``diverged`` as in ``goto``.
"""

from __future__ import annotations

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
    max_error_param,
    min_duration_param,
    position,
    prepare_flight,
    reference_to,
    speed_param,
    tolerance_param,
    velocity_tolerance_param,
)


class Takeoff(Behavior):
    """Arm if needed and climb to ``height``; refuse (``manual``) while the pilot holds it."""

    name = "takeoff"
    summary = ("Arm the motors if needed and climb to 'height'; 'manual' without spinning up "
               "while the pilot's switch is off SDK.")
    params_schema = params_object({
        "height": quantity_param("m", "World z of the vehicle to climb to (the original's "
                                 "take-off height was 0.8 m, aa §7.2)", default=1.2,
                                 minimum=0.2, maximum=20.0),
        "speed": speed_param("Average climb speed of the reference", 0.3),
        "min_duration": min_duration_param(3.0),
        "tolerance": tolerance_param("Distance from the take-off point within which the "
                                     "climb is done", 0.1),
        "velocity_tolerance": velocity_tolerance_param(),
        "max_error": max_error_param(0.5),
        "settle_timeout": quantity_param(
            "s", "How long after the reference ends the vehicle may take to settle before "
            "the behavior fails with 'diverged'", default=5.0, exclusive_minimum=0.0,
            maximum=600.0),
        "arm_timeout": quantity_param("s", "How long to wait for the motors to arm before "
                                      "failing with 'not_armed'", default=3.0,
                                      exclusive_minimum=0.0, maximum=60.0),
    })
    success_outcomes = ("done",)
    failure_outcomes = ("manual", "not_armed", "diverged")
    hands_off_outcomes = ("manual", "not_armed")
    reads = (*FLIGHT_READS, *OBSERVED_READS, "autopilot.sdk_mode", "autopilot.armed")
    publishes = flight_publishes("takeoff")
    can_block = False
    needs = {"sdk_mode": "manual"}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._leg: Leg | None = None
        self._height_m = 1.2
        self._arm_deadline_s = 0.0
        self._climbing = False

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._leg = Leg.from_params(params)
        self._height_m = float(params["height"])
        self._arm_deadline_s = t + float(params["arm_timeout"])
        self._climbing = False

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        assert self._leg is not None, "step() before start()"
        signals = ctx.signals
        if not signals["autopilot.sdk_mode"]:
            return StepResult("manual")
        if not self._climbing:
            if not signals["autopilot.armed"]:
                if t >= self._arm_deadline_s:
                    return StepResult("not_armed")
                return StepResult(Status.RUNNING, {"motors": "arm"})
            here = position(signals)
            yaw = float(signals["pose.yaw"])
            reference = reference_to(here, yaw, (here[0], here[1], self._height_m), yaw,
                                     self._leg.speed_m_s, self._leg.min_duration_s)
            self._flight.begin(t, reference, "accel", signals)
            self._climbing = True
        commands = self._flight.command(t, signals)
        outcome = self._flight.judge(t, signals, self._leg)
        status: Status | str = Status.RUNNING if outcome is None else outcome
        return StepResult("done" if status == "reached" else status, commands,
                          self._flight.estimates())
