"""``release``: open the gripper while moving gently away, and wait a moment.

Sends ``gripper: release`` on its first tick (the magnet's polarity flip pushes what it holds
off the pad: a package onto its slot, the sensor payload against the wall) while the vehicle
moves away at ``speed`` (from the surface ``track_roi`` published, against its normal;
without one, against the heading), its push or pull limited to ``force`` / ``mass`` (the
:class:`ForceLoop` of ``press`` and ``check_adhesion``, so a release that follows the
adhesion check continues its pull without a jolt); ``released`` after ``wait``. Moving away
matters: the magnet attaches again whenever the pad lands on a plate anew, and a controller
that levelled the vehicle at once after a pull would swing the pad straight back onto the
payload it just let go.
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
from missionlang_behaviors._flight import FLIGHT_READS
from missionlang_behaviors._manipulation import (
    SURFACE_READS,
    ForceLoop,
    contact_force,
    prepare_manipulation,
    surface_setup,
)


class Release(Behavior):
    """Release the gripper while moving away; ``released`` after ``wait``."""

    name = "release"
    summary = ("Release the gripper while moving gently away from the surface; 'released' "
               "after 'wait'.")
    params_schema = params_object({
        "wait": quantity_param("s", "How long after the release the behavior ends",
                               default=0.5, minimum=0.0, maximum=60.0),
        "speed": quantity_param("m/s", "Speed away from the surface meanwhile", default=0.1,
                                minimum=0.0, maximum=1.0),
        "force": quantity_param("N", "Force limit of the motion away", default=1.0,
                                exclusive_minimum=0.0, maximum=50.0),
        "mass": quantity_param("kg", "The vehicle's mass with its arm, to turn the force "
                               "limit into an acceleration", default=3.2,
                               exclusive_minimum=0.0, maximum=100.0),
    })
    success_outcomes = ("released",)
    failure_outcomes = ()
    reads = (*FLIGHT_READS, *SURFACE_READS)
    publishes = ()
    can_block = False
    needs = {"sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._loop = ForceLoop()
        self._until_s = 0.0
        self._sent = False

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._until_s = t + float(params["wait"])
        self._sent = False
        direction, _ = surface_setup(params, ctx.signals)
        self._loop = ForceLoop()
        self._loop.begin(t, ctx.signals, direction, -float(params["speed"]),
                         float(params["force"]), float(params["mass"]))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        force = contact_force(ctx.signals, self._loop.direction)
        commands = self._loop.command(t, ctx.signals, force)
        if not self._sent:
            commands["gripper"] = "release"
            self._sent = True
        status: Status | str = "released" if t >= self._until_s else Status.RUNNING
        return StepResult(status, commands)
