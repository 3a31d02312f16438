"""``press``: push towards the surface until the contact force holds beyond a threshold.

The original's PlaceState (aa §4.5): move towards the surface and press, ending when the
contact-force estimate along the surface normal falls below a (negative) threshold. The
direction is into the surface ``track_roi`` published (against ``roi.normal_*``), else towards
``x``, else along the heading; the height is ``z``, else the current one (servo to the
pre-placing pose first: ``visual_servo`` with ``frame: surface``).

A position loop against a wall only presses with its gain times its error (m K_p e, a fraction
of a newton here), so the push is a force command instead (:class:`ForceLoop`): a velocity loop
along the normal (``speed`` towards the surface) whose integral and output are limited to
``force`` / ``mass``. In free flight it approaches at ``speed`` (proportional only, so it
does not wind up and hit the wall fast); once the contact-force estimate shows the wall
pushing back, the velocity error stays, the integral climbs to the limit, and the vehicle
leans into the wall with ``force`` (the acceleration controller pitching the thrust, the other
axes held). The
estimate (``estimator.contact_force``, N, world axes; negative when the wall pushes back) is
read along the normal: ``contact`` once it has stayed below -``threshold`` for ``hold`` (long
enough for an adhesive to take: the world's payload needs its press held for a dwell).
On the way in it also measures the estimate's free-flight level along the normal (the mean
from ``BASELINE_SETTLE_S`` after the start until the first sign of contact), published as
``press.baseline``: the IMU's attitude bias (0.5 deg of pitch reads as about 0.3 N) and wind
drag, which ``check_adhesion`` takes off its reading.
Freeze the thrust-gain estimator for the press (the mission's ``estimator: {thrust_gain:
freeze}`` action), as the original does, so the push is not absorbed into k_t. There is no
timeout of its own: give the state an ``after:`` edge.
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
from missionlang.signals import SignalSpec, SignalType
from missionlang_behaviors._flight import FLIGHT_READS
from missionlang_behaviors._manipulation import (
    CONTACT_ONSET_N,
    SURFACE_READS,
    ForceLoop,
    contact_force,
    prepare_manipulation,
    surface_params,
    surface_setup,
)

#: How long after the start the baseline waits (s, mine): the mission resets the contact-force
#: estimate on entry, and the estimate takes a few tenths of a second to settle from zero.
BASELINE_SETTLE_S = 0.5


class Press(Behavior):
    """Push into the surface with a limited force until the contact force holds; ``contact``."""

    name = "press"
    summary = ("Push towards the surface with a limited force until the contact-force "
               "estimate stays below -threshold for 'hold'; 'contact'.")
    params_schema = params_object({
        **surface_params(),
        "speed": quantity_param("m/s", "Approach speed towards the surface", default=0.15,
                                exclusive_minimum=0.0, maximum=1.0),
        "force": quantity_param("N", "The push: the force limit of the loop along the normal",
                                default=8.0, exclusive_minimum=0.0, maximum=50.0),
        "threshold": quantity_param("N", "Contact when the force along the normal is below "
                                    "minus this", default=3.0, exclusive_minimum=0.0,
                                    maximum=50.0),
        "hold": quantity_param("s", "How long the force must stay beyond the threshold",
                               default=1.0, minimum=0.0, maximum=60.0),
    })
    success_outcomes = ("contact",)
    failure_outcomes = ()
    reads = (*FLIGHT_READS, *SURFACE_READS)
    publishes = (SignalSpec("press.force", SignalType.FLOAT, "N",
                            "the contact-force estimate along the surface normal (negative: "
                            "pressing)", source="behavior:press"),
                 SignalSpec("press.baseline", SignalType.FLOAT, "N",
                            "the estimate along the normal in free flight before the contact "
                            "(IMU bias, wind; 0 until measured)", source="behavior:press"))
    can_block = True
    needs = {"arm_power": None, "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._loop = ForceLoop()
        self._params: Mapping[str, Any] = {}
        self._below_since: float | None = None
        self._start_s = 0.0
        self._touched = False
        self._baseline_sum = 0.0
        self._baseline_n = 0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        self._below_since = None
        self._start_s = t
        self._touched = False
        self._baseline_sum, self._baseline_n = 0.0, 0
        direction, z = surface_setup(params, ctx.signals)
        self._loop = ForceLoop()
        self._loop.begin(t, ctx.signals, direction, float(params["speed"]),
                         float(params["force"]), float(params["mass"]), z)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        force = contact_force(ctx.signals, self._loop.direction)
        commands = self._loop.command(t, ctx.signals, force)
        status: Status | str = Status.RUNNING
        if force < -float(self._params["threshold"]):
            if self._below_since is None:
                self._below_since = t
            if t - self._below_since >= float(self._params["hold"]):
                status = "contact"
        else:
            self._below_since = None
        if force < -CONTACT_ONSET_N:
            self._touched = True
        elif not self._touched and t - self._start_s >= BASELINE_SETTLE_S - 1e-9:
            self._baseline_sum += force
            self._baseline_n += 1
        baseline = self._baseline_sum / self._baseline_n if self._baseline_n else 0.0
        return StepResult(status, commands, {"press.force": force, "press.baseline": baseline})
