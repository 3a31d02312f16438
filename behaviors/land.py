"""``land``: descend at a steady speed until on the ground, then disarm the motors.

The reference holds x, y and heading and lowers z at ``speed`` (reached smoothly, with the time
constant ``ramp``) without end, so the vehicle touches down at that speed and the controller's
thrust falls once the ground stops it. On the ground means ``pose.z`` below
``touchdown_height`` and the vertical speed below ``still_speed`` for ``dwell`` (the original
took z < 0.1 m at once, aa §4.1); then the behavior commands ``motors: disarm`` with zero
thrust and ends with ``done`` when ``autopilot.armed`` turns false (``not_disarmed`` after
``disarm_timeout``). Already disarmed, it is ``done`` at once. ``manual`` when the pilot's
switch leaves SDK mode (the pilot lands); ``diverged`` when the vehicle stays more than
``max_error`` above the descending reference, e.g. on something it cannot land through.
``tipped`` instead of ``done`` when the vehicle, down and disarmed, rolls or pitches more than
``max_tilt``: on its side (at the foot of a wall, on a package) is a crash, never a landing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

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
    flight_publishes,
    max_error_param,
    position,
    prepare_flight,
    speed_param,
)

if TYPE_CHECKING:
    from missionlang.control.trajectory import Sample

#: Zero thrust, level: what the autopilot gets once the vehicle is down.
_IDLE = {"roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rate_rad_s": 0.0, "thrust_normalised": 0.0}
#: The descending reference stops this far below the start, so a landing that cannot end
#: (a switch that never comes) does not ask for ever less thrust (mine).
_MAX_DESCENT_M = 100.0


class Descent:
    """A reference over (x, y, z, yaw) that holds x, y, yaw and descends at ``speed_m_s``,
    its vertical speed ``v (1 - exp(-t / ramp))`` (velocity and acceleration exact)."""

    def __init__(self, start: tuple[float, float, float], yaw_rad: float, speed_m_s: float,
                 ramp_s: float) -> None:
        self._start = (*start, yaw_rad)
        self._speed = speed_m_s
        self._ramp = ramp_s

    @property
    def duration_s(self) -> float:
        return math.inf

    def sample(self, t: float) -> Sample:
        import numpy as np  # loaded with the flight (the sim has it already), not at compile

        t = max(t, 0.0)
        v, tau = self._speed, self._ramp
        fade = math.exp(-t / tau)
        depth = min(v * (t - tau * (1.0 - fade)), _MAX_DESCENT_M)
        p = np.array(self._start, dtype=np.float64)
        p[2] -= depth
        vel = np.zeros(4)
        acc = np.zeros(4)
        if depth < _MAX_DESCENT_M:
            vel[2] = -v * (1.0 - fade)
            acc[2] = -v * fade / tau
        return p, vel, acc

    def derivative(self, t: float, order: int) -> Any:
        """The ``order``-th time derivative (1-4) at ``t`` (x, y, yaw: 0), t clamped to 0 as
        :meth:`sample` clamps it: the exponential's, exact."""
        import numpy as np

        if order not in (1, 2, 3, 4):
            raise ValueError(f"order must be 1 to 4, got {order!r}")
        t = max(t, 0.0)
        v, tau = self._speed, self._ramp
        out = np.zeros(4)
        if min(v * (t - tau * (1.0 - math.exp(-t / tau))), _MAX_DESCENT_M) < _MAX_DESCENT_M:
            fade = math.exp(-t / tau)
            # the velocity -v + v e^(-t/tau), differentiated order - 1 times
            out[2] = (-v * (1.0 - fade) if order == 1
                      else v * (-1.0) ** (order - 1) * fade / tau ** (order - 1))
        return out


class Land(Behavior):
    """Descend at ``speed`` until on the ground for ``dwell``, disarm, ``done``."""

    name = "land"
    summary = ("Descend at 'speed' until on the ground (low and still for 'dwell'), then "
               "disarm the motors; 'done' when disarmed.")
    params_schema = params_object({
        "speed": speed_param("Descent speed, and so the touch-down speed", 0.3),
        "ramp": quantity_param("s", "Time constant with which the descent speed is reached",
                               default=1.0, exclusive_minimum=0.0, maximum=10.0),
        "touchdown_height": quantity_param(
            "m", "pose.z below which a still vehicle is on the ground (the sim's landed "
            "vehicle rests at 0.31 m, its landing gear's height)", default=0.4, minimum=0.0,
            maximum=10.0),
        "still_speed": quantity_param("m/s", "Vertical speed below which the vehicle counts "
                                      "as still", default=0.05, exclusive_minimum=0.0,
                                      maximum=1.0),
        "dwell": quantity_param("s", "How long it must be low and still before disarming",
                                default=0.5, minimum=0.0, maximum=10.0),
        "disarm_timeout": quantity_param("s", "How long to wait for the motors to disarm "
                                         "before failing with 'not_disarmed'", default=2.0,
                                         exclusive_minimum=0.0, maximum=60.0),
        "max_error": max_error_param(1.0),
        "max_tilt": quantity_param("rad", "Roll or pitch beyond which a vehicle down on the "
                                   "ground is not standing on its gear: 'tipped', not 'done'",
                                   default=math.radians(20.0), exclusive_minimum=0.0,
                                   maximum=math.pi / 2),
    })
    success_outcomes = ("done",)
    failure_outcomes = ("manual", "not_disarmed", "diverged", "tipped")
    lands = True
    hands_off_outcomes = ("done", "manual", "not_disarmed", "tipped")
    reads = (*FLIGHT_READS, *OBSERVED_READS, "autopilot.sdk_mode", "autopilot.armed")
    publishes = flight_publishes("land")
    can_block = False
    needs = {"sdk_mode": "manual"}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        import numpy  # noqa: F401

        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._params: dict[str, float] = {}
        self._low_since_s: float | None = None
        self._disarm_deadline_s: float | None = None

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = {k: float(params[k]) for k in (
            "speed", "ramp", "touchdown_height", "still_speed", "dwell", "disarm_timeout",
            "max_error", "max_tilt")}
        descent = Descent(position(ctx.signals), float(ctx.signals["pose.yaw"]),
                          self._params["speed"], self._params["ramp"])
        self._flight.begin(t, descent, "accel", ctx.signals)
        self._low_since_s = None
        self._disarm_deadline_s = None

    def _tilted(self, signals: Mapping[str, Any]) -> bool:
        limit = self._params["max_tilt"]
        return any(abs(float(signals.get(k, 0.0))) > limit for k in ("pose.roll", "pose.pitch")
                   if isinstance(signals.get(k), (int, float)))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        signals, p = ctx.signals, self._params
        if not signals["autopilot.armed"]:  # down and off, whoever holds the switch
            # upright on its gear, or on its side at the foot of a wall: a crash, said so
            return StepResult("tipped" if self._tilted(signals) else "done",
                              {"rpyt": dict(_IDLE)})
        if not signals["autopilot.sdk_mode"]:
            return StepResult("manual")
        if self._disarm_deadline_s is not None:
            if t >= self._disarm_deadline_s:
                return StepResult("not_disarmed", {"rpyt": dict(_IDLE)})
            return StepResult(Status.RUNNING, {"rpyt": dict(_IDLE), "motors": "disarm"})
        commands = self._flight.command(t, signals)
        low = (float(signals["pose.z"]) < p["touchdown_height"]
               and abs(float(signals["velocity.z"])) < p["still_speed"])
        if not low:
            self._low_since_s = None
        elif self._low_since_s is None:
            self._low_since_s = t
        if self._low_since_s is not None and t - self._low_since_s >= p["dwell"]:
            self._disarm_deadline_s = t + p["disarm_timeout"]
            return StepResult(Status.RUNNING, {"rpyt": dict(_IDLE), "motors": "disarm"})
        status: Status | str = "diverged" if (self._flight.error_m > p["max_error"]
                                              or self._flight.overwhelmed) else Status.RUNNING
        return StepResult(status, commands, self._flight.estimates())
