"""What the built-in flight behaviors share: flying a reference with the chosen controller.

Owns :class:`ReferenceFlight` (one degree-9 reference or hold point flown with the paper's
acceleration-based controller or its MPC, one ``rpyt`` command per tick), the reading of the
vehicle state from the signal table (:func:`vehicle_state`), the common param schemas
(``controller``, speeds, tolerances, the tracking-error bound) and the signals every flight
behavior reads. Not a behavior itself (the leading underscore): ``takeoff``, ``land``,
``hover``, ``goto`` and ``waypoints`` import it.

The behaviors run the controller themselves and send the autopilot roll, pitch, yaw rate and
normalised thrust, as the paper's architecture has it (section III); the platform's own
position loop is not used. Two additions to the bare control layer make the loop hold
position on a real (or simulated) vehicle:

* integral action on the horizontal position error, as the original's deployed RPYT velocity
  controller has (aa §7.2, ki_xy 0.5): a steady push (wind, an attitude bias the autopilot
  holds) otherwise leaves a standing offset of a / Kp. It enters as a disturbance estimate:
  subtracted from the acceleration controller's feed-forward, and the MPC's external
  acceleration a_ext;
* in free flight (``ReferenceFlight(observe=True)``: takeoff, hover, goto, waypoints, land,
  the arm's hold, the package search) a disturbance observer on top: the estimator's external
  acceleration (paper section IV-C, eq. 15; ``estimator.external_acceleration.*``) less the
  modelled air drag, added to the integral's estimate. The integral alone needs seconds to
  build up and lets a sudden push of 5 N carry a 3.2 kg vehicle 0.8 m off its reference
  (past ``max_error``); the observer acts within its filter's time. The total is limited to
  :data:`MAX_DISTURBANCE_M_S2` (docs/control.md states the limit and how it was measured); a
  push beyond it for :data:`OVERWHELMED_S` makes the flight report ``diverged`` at once
  instead of drifting until it strays. Behaviors that touch something on purpose (the visual
  servo and press at a wall or a package, the pick, the retreat from a stuck payload) fly
  without it: there the external force is the contact the mission wants, and compensating it
  would push harder and harder;
* the MPC gets the Euler-angle rates it models from the change of roll and pitch between
  ticks (the signal table has no gyro), and sends its command two model steps (40 ms) ahead
  to cover the autopilot's command delay and attitude lag (aa §6.9 looks ahead for the same
  reason); the acceleration controller takes its feed-forward from the reference a command
  delay ahead, through the inverse of the autopilot's second-order attitude response (the
  reference's jerk and snap, :func:`~missionlang.control.acceleration.attitude_feedforward`),
  plus the air drag on the reference velocity.

The disturbance estimate takes seconds to build up, and every state of a mission runs a
fresh flight, so each flight behavior publishes it (:func:`flight_publishes`, the shared prefix
``flight.``) and the next one starts from the latest values in the signal table instead of
from zero: the hand-over between states is then seamless, through the one channel a mission
has, not through shared memory.

Time comes only as ``t``; the flight keeps its own state, which :meth:`ReferenceFlight.begin`
resets (to the published estimates), so a behavior instance can be reused. Imports the
control layer and the signal specs; the numpy-based parts of it (references, the MPC) only
when a flight starts, so that compiling a mission (``missionlang validate``) stays light.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from missionlang.behavior import quantity_param
from missionlang.control.acceleration import (
    AccelerationController,
    AttitudeResponse,
    RPYTCommand,
    TrackingReference,
    VehicleState,
    attitude_feedforward,
    body_rates_from_rpy_rates,
)
from missionlang.control.config import AccelerationControllerConfig
from missionlang.signals import SignalSpec, SignalType

if TYPE_CHECKING:  # numpy, scipy and CasADi load when a flight starts, not when it compiles
    from missionlang.control.mpc import MPCController
    from missionlang.control.trajectory import ReferenceTrajectory, RestToRest

__all__ = [
    "ATTITUDE_RESPONSE",
    "CONTROLLERS",
    "DRAG_PER_S",
    "FLIGHT_GAINS",
    "FLIGHT_READS",
    "INTEGRAL_GAIN_PER_S3",
    "MAX_DISTURBANCE_M_S2",
    "MAX_LEAD_M_S2",
    "OBSERVED_READS",
    "Leg",
    "ReferenceFlight",
    "controller_param",
    "flight_publishes",
    "leg_params",
    "prepare_flight",
    "shared_mpc",
    "max_error_param",
    "position",
    "reference_to",
    "rpyt",
    "speed",
    "speed_param",
    "target_of",
    "tolerance_param",
    "velocity_tolerance_param",
    "vehicle_state",
]

CONTROLLERS = ("accel", "mpc")

#: The estimates a flight hands to the next one: name -> (unit, doc).
_ESTIMATES = {
    "flight.disturbance.x": ("m/s^2", "the flight behaviors' integral estimate of a steady "
                             "horizontal disturbance acceleration (wind), x"),
    "flight.disturbance.y": ("m/s^2", "the flight behaviors' integral estimate of a steady "
                             "horizontal disturbance acceleration (wind), y"),
}


#: The tracking errors a flight publishes every tick: the reference now less the measured
#: state (the campaign's mean absolute errors, as the paper's Table I reports them).
_TRACKING = {
    "flight.error.x": ("m", "tracking error of the flight's reference: reference x less pose.x"),
    "flight.error.y": ("m", "tracking error: reference y less pose.y"),
    "flight.error.z": ("m", "tracking error: reference z less pose.z"),
    "flight.error.yaw": ("rad", "tracking error: reference yaw less pose.yaw, wrapped to ±π"),
    "flight.error.speed": ("m/s", "magnitude of the reference velocity less the velocity"),
}


def flight_publishes(behavior: str) -> tuple[SignalSpec, ...]:
    """The estimate and tracking-error signals, as ``behavior`` declares them (every flight
    behavior publishes the same names; the latest value wins)."""
    return tuple(SignalSpec(name, SignalType.FLOAT, unit, doc, source=f"behavior:{behavior}")
                 for name, (unit, doc) in (*_ESTIMATES.items(), *_TRACKING.items()))


#: The signals every flight behavior reads (SI values); the ``flight.`` ones are absent until
#: a flight behavior has run.
FLIGHT_READS: tuple[str, ...] = (
    "pose.x", "pose.y", "pose.z", "pose.roll", "pose.pitch", "pose.yaw",
    "velocity.x", "velocity.y", "velocity.z", "estimator.thrust_gain", *_ESTIMATES,
)
#: What a free flight (``ReferenceFlight(observe=True)``) reads besides: the disturbance
#: observer's input.
OBSERVED_READS: tuple[str, ...] = ("estimator.external_acceleration.x",
                                   "estimator.external_acceleration.y")

#: Gains of the acceleration controller as the flight behaviors fly it (mine, tuned in the
#: sim). The paper's deployed gains (Kp 2 / 1, Kd 5 / 7, control/config.py) limit-cycle on an
#: autopilot whose attitude responds at 4 rad/s behind a 20 ms delay (the simulation's,
#: aa §6.9), as docs/adapters.md reports for the sim's own position loop (30 s hover after a
#: 10 cm step: pitch std 0.008-0.010 rad, x swinging +-2 cm). Horizontally the deployed Kp 2
#: is kept with Kd 3.5: the same step overshoots 0.7-1.2 cm without the integral (2.5-3.5 cm
#: with it) and then holds within +-1 cm, pitch std 0.0015 rad; Kp 3 / Kd 4 limit-cycles
#: (pitch std 0.013 rad). pick_place, 8 seeds, x MAE: Kp/Kd 1/2.5 (the earlier gains, with
#: z 1/2.5) 1.36 cm, 1.5/3 0.92, 2/3 0.92, 1.5/3.5 0.77, 2/3.5 0.80, 2/4 0.82, 2.5/4 0.96.
#: Vertically the thrust acts without the attitude's lag, so z takes stiffer gains: a 10 cm
#: step at Kp 6 / Kd 5 settles in 1.7 s with 2 mm of overshoot; z MAE (8 seeds) 1/2.5
#: 0.64 cm, 2/3 0.46, 4/4 0.31, 4/5 0.29, 6/5 0.24, 9/6 0.20. The feed-forward through the
#: attitude's response (:func:`attitude_feedforward`, below) does most of the work.
FLIGHT_GAINS = AccelerationControllerConfig(
    position_gain_xy_per_s2=2.0, position_gain_z_per_s2=6.0, velocity_gain_xy_per_s=3.5,
    velocity_gain_z_per_s=5.0, max_feedback_acc_m_s2=2.0)

#: Integral gain on the horizontal position error (aa §7.2, RPYT velocity controller ki_xy
#: 0.5; the original integrates the velocity error, this integrates the position error, which
#: is what removes a standing offset), in (m/s^2) per (m s). With the gains above, 0.25, 0.5
#: and 1.0 gave x MAE 0.78, 0.80 and 0.84 cm in pick_place (8 seeds).
INTEGRAL_GAIN_PER_S3 = 0.5
#: Anti-windup: the integral's disturbance estimate is clamped to this norm (m/s^2, mine: a
#: tenth of g).
MAX_INTEGRAL_M_S2 = 1.0
#: The largest horizontal disturbance a free flight compensates, the integral's and the
#: observer's together (m/s^2): a quarter of g, 7.8 N on the default 3.2 kg vehicle, a tilt
#: of 14 degrees. The sensor press pushes 3-5 N (the wall world's threshold). The limit is
#: measured by benchmarks/bench_disturbance.py (docs/control.md has its table).
MAX_DISTURBANCE_M_S2 = 0.25 * 9.81
#: The observer leaves this much of what it sees to the integral (m/s^2, mine): the wind,
#: the arm's swing and the estimator's lag in a move stay under it (0.05-0.12 m/s^2 in a
#: 1.1 m goto), and compensating them cost the goto's tracking a centimetre; a push of 1 N
#: or more (0.3 m/s^2 on 3.2 kg) passes it.
DEADBAND_M_S2 = 0.15
#: How long the observed disturbance may stay beyond the limit before the flight reports
#: ``diverged`` (s, mine: the observer's filter settles in about this).
OVERWHELMED_S = 0.5
#: The contact-force estimator's exponential filter, per sample (estimation/config.py
#: ContactForceConfig.mixing_gain, aa §6.8: 0.1), which the observer's drag term follows.
_ESTIMATOR_MIXING = 0.1
#: The estimator's external acceleration the observer reads (x, y).
_OBSERVED = OBSERVED_READS
#: The autopilot's attitude response the feed-forward inverts (aa §6.9: the MPC's model, the
#: sim's autopilot) and its command delay (20 ms, the sim's; docs/vehicle.md). The reference
#: is sampled this delay plus half a control tick ahead (a command holds for a tick: on
#: average it acts half a tick after it is sent); in pick_place (8 seeds) a lead of 0.01,
#: 0.03 (this) and 0.06 s gave x MAE 0.77, 0.80 and 1.17 cm.
ATTITUDE_RESPONSE = AttitudeResponse()
#: The control tick assumed before a flight's second command (s; the missions run at 50 Hz).
NOMINAL_TICK_S = 0.02
#: The largest lead (jerk and snap terms) the feed-forward adds (m/s^2, mine): the missions'
#: quickest references need up to 2.2 m/s^2 (0.43 m in 2 s, the visual servo's shortest), a
#: 2 cm correction in poke_grasp's old 0.5 s grip check asked for 9 m/s^2, a tilt the
#: autopilot cannot follow (the tilt-limited command's thrust then threw the vehicle up and
#: back, and the pick lost the package's marker).
MAX_LEAD_M_S2 = 2.5
#: Feed-forward of the air drag on the reference velocity (1/s: m/s^2 per m/s, horizontal).
#: Measured in the sim: constant-velocity references at +-0.6 m/s on three seeds, the
#: integral's steady estimate in the cruise against the one in hover, 0.094 +- 0.02 /s (the
#: sim's rotor drag, 0.3 kg/s on the default world's 3.2 kg). Without it the integral makes up
#: the drag only after seconds, so every move lags: x MAE 1.12 cm without, 0.80 cm with it.
DRAG_PER_S = 0.094
#: The MPC sends the command this many model steps (20 ms each) ahead, to cover the
#: autopilot's command delay (the original looks ahead up to 0.2 s, aa §6.9). In the sim one
#: step oscillated after about 10 s of hover; two held 30 s within 3 cm on four seeds.
MPC_LOOK_AHEAD_STEPS = 2


def controller_param() -> dict[str, Any]:
    """The ``controller`` param: which of the paper's controllers flies the reference."""
    return {
        "description": "Which controller flies the reference: 'accel', the acceleration-based "
                       "controller (paper eq. 1-6), or 'mpc', the model predictive controller "
                       "(eq. 7-9)",
        "enum": list(CONTROLLERS),
        "default": "accel",
    }


def speed_param(doc: str, default: float) -> dict[str, Any]:
    """An average speed of a degree-9 reference (the peak is 2.46 times larger, aa §6.6)."""
    return quantity_param("m/s", doc, default=default, exclusive_minimum=0.0, maximum=1.5)


def min_duration_param(default: float = 4.0) -> dict[str, Any]:
    return quantity_param("s", "Shortest duration of the reference, however short the "
                          "distance (aa §7.2 min_tf 4 s)", default=default, minimum=0.1,
                          maximum=120.0)


def tolerance_param(doc: str, default: float) -> dict[str, Any]:
    return quantity_param("m", doc, default=default, exclusive_minimum=0.0, maximum=5.0)


def velocity_tolerance_param() -> dict[str, Any]:
    return quantity_param("m/s", "Speed below which the vehicle counts as stopped (aa §7.1 "
                          "velocity tolerance 0.1 m/s)", default=0.1, exclusive_minimum=0.0,
                          maximum=2.0)


def max_error_param(default: float) -> dict[str, Any]:
    return quantity_param("m", "Distance from the reference beyond which the flight has "
                          "diverged and the behavior fails", default=default,
                          exclusive_minimum=0.0, maximum=50.0)


def leg_params() -> dict[str, dict[str, Any]]:
    """The params of one leg of flight to a target (``goto``, each leg of ``waypoints``)."""
    return {
        "controller": controller_param(),
        "speed": speed_param("Average speed of the reference (its peak is 2.46 times it)",
                             0.3),
        "min_duration": min_duration_param(),
        "tolerance": tolerance_param("Distance from the target within which it counts as "
                                     "reached", 0.08),
        "velocity_tolerance": velocity_tolerance_param(),
        "max_error": max_error_param(0.5),
        "settle_timeout": quantity_param(
            "s", "How long after the reference ends the vehicle may take to come within "
            "tolerance and slow down before the behavior fails with 'diverged'", default=5.0,
            exclusive_minimum=0.0, maximum=600.0),
    }


@dataclass(frozen=True)
class Leg:
    """The settings of one leg (the :func:`leg_params`, in SI)."""

    speed_m_s: float
    min_duration_s: float
    tolerance_m: float
    velocity_tolerance_m_s: float
    max_error_m: float
    settle_timeout_s: float

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> Leg:
        return cls(float(params["speed"]), float(params["min_duration"]),
                   float(params["tolerance"]), float(params["velocity_tolerance"]),
                   float(params["max_error"]), float(params["settle_timeout"]))


def target_of(params: Mapping[str, Any], here: Sequence[float], origin: Sequence[float],
              relative: bool) -> tuple[float, float, float]:
    """The target position from the params ``x``/``y``/``z`` (each absent: ``here``'s), as
    offsets from ``origin`` when ``relative``."""
    out = []
    for i, axis in enumerate("xyz"):
        if axis not in params:
            out.append(float(here[i]))
        elif relative:
            out.append(float(origin[i]) + float(params[axis]))
        else:
            out.append(float(params[axis]))
    return (out[0], out[1], out[2])


def vehicle_state(signals: Mapping[str, Any],
                  angular_velocity_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
                  ) -> VehicleState:
    """The controllers' view of the vehicle from this tick's signals (SI)."""
    kt = float(signals["estimator.thrust_gain"])
    return VehicleState(
        position_m=(float(signals["pose.x"]), float(signals["pose.y"]),
                    float(signals["pose.z"])),
        velocity_m_s=(float(signals["velocity.x"]), float(signals["velocity.y"]),
                      float(signals["velocity.z"])),
        yaw_rad=float(signals["pose.yaw"]), roll_rad=float(signals["pose.roll"]),
        pitch_rad=float(signals["pose.pitch"]), angular_velocity_rad_s=angular_velocity_rad_s,
        thrust_gain_m_s2=kt if kt > 0.0 else None)


def _estimate(signals: Mapping[str, Any], name: str) -> float:
    value = signals.get(name)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return 0.0


def position(signals: Mapping[str, Any]) -> tuple[float, float, float]:
    return (float(signals["pose.x"]), float(signals["pose.y"]), float(signals["pose.z"]))


def speed(signals: Mapping[str, Any]) -> float:
    return math.sqrt(sum(float(signals[f"velocity.{a}"]) ** 2 for a in "xyz"))


def rpyt(cmd: RPYTCommand) -> dict[str, Any]:
    """The ``rpyt`` command for the adapter."""
    return {"rpyt": {"roll_rad": cmd.roll_rad, "pitch_rad": cmd.pitch_rad,
                     "yaw_rate_rad_s": cmd.yaw_rate_rad_s,
                     "thrust_normalised": cmd.thrust_normalised}}


def reference_to(start: Sequence[float], start_yaw_rad: float, goal: Sequence[float],
                 goal_yaw_rad: float, speed_m_s: float, min_duration_s: float) -> RestToRest:
    """The degree-9 rest-to-rest reference over (x, y, z, yaw) from a pose to a pose, with the
    original's duration rule (aa §6.6) and the turn taken the short way."""
    from missionlang.control.trajectory import duration_for, rest_to_rest

    turn = math.remainder(goal_yaw_rad - start_yaw_rad, 2.0 * math.pi)
    distance = math.dist(start, goal)
    duration = duration_for(distance, speed_m_s, min_duration_s)
    return rest_to_rest([*start, start_yaw_rad], [*goal, start_yaw_rad + turn], duration)


_MPC_BY_THREAD: dict[int, MPCController] = {}


def shared_mpc() -> MPCController:
    """The calling thread's MPC controller, built (its CasADi functions compiled) on first use.
    One interpreter runs one behavior at a time and ``begin`` resets the controller, so every
    flight of a thread can share it: a flight that starts in a tick then compiles nothing."""
    key = threading.get_ident()
    mpc = _MPC_BY_THREAD.get(key)
    if mpc is None:
        from missionlang.control.mpc import MPCConfig, MPCController

        mpc = _MPC_BY_THREAD[key] = MPCController(
            MPCConfig(look_ahead_steps=MPC_LOOK_AHEAD_STEPS))
    return mpc


def prepare_flight(params: Mapping[str, Any]) -> None:
    """Behavior.prepare for the behaviors that fly a ReferenceFlight: the references (numpy)
    always, and the MPC (scipy, CasADi, its compiled model) when ``controller`` is ``mpc``."""
    import missionlang.control.trajectory  # noqa: F401

    if params.get("controller") == "mpc":
        shared_mpc()


class ReferenceFlight:
    """Flies one reference trajectory over (x, y, z, yaw) with the chosen controller.

    :meth:`begin` takes the reference (time 0 of it at ``t``) and the controller and forgets
    everything of the previous flight; :meth:`command` is called once per tick and returns
    the ``rpyt`` command. The MPC is built on first use and kept for the instance's life
    (building it compiles its CasADi functions); the acceleration controller is stateless.
    """

    def __init__(self, *, observe: bool = False) -> None:
        self.observe = observe
        self._accel = AccelerationController(FLIGHT_GAINS)
        self._mpc: MPCController | None = None
        self._kind = "accel"
        self._trajectory: ReferenceTrajectory | None = None
        self._start_s = 0.0
        self._disturbance = [0.0, 0.0, 0.0]
        self._compensated = (0.0, 0.0, 0.0)  # the integral's and the observer's, limited
        self._observed_m_s2 = 0.0  # the size of the observed disturbance, last tick
        self._drag_velocity = [0.0, 0.0]  # the velocity through the estimator's filter
        self._beyond_since: float | None = None  # since when the observed push is too large
        self.overwhelmed = False  # beyond the limit for OVERWHELMED_S
        self._last: tuple[float, float, float, float] | None = None  # t, roll, pitch, yaw
        self._last_t: float | None = None
        self.error_m = 0.0  # distance from the reference at the last command
        # reference less measurement at the last command: x, y, z (m), yaw (rad), speed (m/s)
        self._errors: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def begin(self, t: float, trajectory: ReferenceTrajectory, controller: str,
              signals: Mapping[str, Any]) -> None:
        """Fly ``trajectory`` from ``t`` on; the estimates start from the latest published
        ones in ``signals`` (zero when no flight behavior has run yet)."""
        if controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
        self._kind = controller
        self._trajectory = trajectory
        self._start_s = t
        self._disturbance = [_estimate(signals, "flight.disturbance.x"),
                             _estimate(signals, "flight.disturbance.y"), 0.0]
        self._compensated = (0.0, 0.0, 0.0)
        self._observed_m_s2 = 0.0
        self._drag_velocity = [float(signals.get("velocity.x", 0.0) or 0.0),
                               float(signals.get("velocity.y", 0.0) or 0.0)]
        self._beyond_since = None
        self.overwhelmed = False
        self._last = None
        self._last_t = None
        self.error_m = 0.0
        self._errors = (0.0, 0.0, 0.0, 0.0, 0.0)
        if controller == "mpc":
            if self._mpc is None:
                self._mpc = shared_mpc()
            self._mpc.reset()
            self._mpc.set_trajectory(trajectory, t)

    def retarget(self, t: float, trajectory: ReferenceTrajectory) -> None:
        """Fly a new reference from ``t`` on, keeping the disturbance estimate and the MPC's
        warm start (the next leg of a waypoint tour)."""
        self._trajectory = trajectory
        self._start_s = t
        if self._mpc is not None and self._kind == "mpc":
            self._mpc.set_trajectory(trajectory, t)

    @property
    def trajectory(self) -> ReferenceTrajectory:
        if self._trajectory is None:
            raise RuntimeError("ReferenceFlight.begin() was not called")
        return self._trajectory

    def estimates(self) -> dict[str, float]:
        """The values of the ``flight.`` signals now (the estimates, and the tracking errors of
        the last command), for ``StepResult.signals``."""
        ex, ey, ez, eyaw, espeed = self._errors
        return {"flight.disturbance.x": self._disturbance[0],
                "flight.disturbance.y": self._disturbance[1],
                "flight.error.x": ex, "flight.error.y": ey, "flight.error.z": ez,
                "flight.error.yaw": eyaw, "flight.error.speed": espeed}

    def judge(self, t: float, signals: Mapping[str, Any], leg: Leg) -> str | None:
        """``reached`` when the reference has ended and the vehicle is within tolerance of its
        goal and slow; ``diverged`` when it strays beyond ``max_error`` from the reference, is
        pushed beyond the disturbance limit (:attr:`overwhelmed`) or has not settled
        ``settle_timeout`` after its end; None while flying."""
        if self.error_m > leg.max_error_m or self.overwhelmed:
            return "diverged"
        late_s = t - self._start_s - self.trajectory.duration_s
        if late_s < 0.0:
            return None
        if (math.dist(position(signals), self.goal()) <= leg.tolerance_m
                and speed(signals) <= leg.velocity_tolerance_m_s):
            return "reached"
        return "diverged" if late_s > leg.settle_timeout_s else None

    def goal(self) -> tuple[float, float, float]:
        """Where the reference ends (a finite one: a degree-9 rest-to-rest reference)."""
        g = self.trajectory.sample(self.trajectory.duration_s)[0]
        return (float(g[0]), float(g[1]), float(g[2]))

    def command(self, t: float, signals: Mapping[str, Any]) -> dict[str, Any]:
        """This tick's ``rpyt`` command towards the reference at ``t``."""
        p, v, a = self.trajectory.sample(t - self._start_s)
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        state = vehicle_state(signals, self._rates(t, signals))
        error = [float(p[i]) - state.position_m[i] for i in range(3)]
        self.error_m = math.sqrt(sum(e * e for e in error))
        dv = [float(v[i]) - state.velocity_m_s[i] for i in range(3)]
        self._errors = (error[0], error[1], error[2],
                        math.remainder(float(p[3]) - state.yaw_rad, 2.0 * math.pi),
                        math.sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]))
        self._integrate(error, dt)
        d = self._compensate(t, signals, state.velocity_m_s)
        if self._kind == "mpc":
            assert self._mpc is not None
            self._mpc.external_acc_m_s2 = (d[0], d[1], d[2])
            reference = TrackingReference((float(p[0]), float(p[1]), float(p[2])),
                                          (float(v[0]), float(v[1]), float(v[2])),
                                          (float(a[0]), float(a[1]), float(a[2])),
                                          yaw_rad=float(p[3]), yaw_rate_rad_s=float(v[3]))
            cmd = self._mpc.update(t, state, reference)
        else:
            # The feed-forward from a little ahead (the command delay), through the inverse of
            # the attitude's response (its lag behind a command), plus the air drag.
            from missionlang.control.trajectory import jerk_and_snap

            ahead = (t - self._start_s + ATTITUDE_RESPONSE.delay_s
                     + 0.5 * (dt if dt > 0.0 else NOMINAL_TICK_S))
            _, v_ahead, a_ahead = self.trajectory.sample(ahead)
            jerk, snap = jerk_and_snap(self.trajectory, ahead)
            ff = attitude_feedforward(
                (float(a_ahead[0]), float(a_ahead[1]), float(a_ahead[2])),
                (float(jerk[0]), float(jerk[1]), float(jerk[2])),
                (float(snap[0]), float(snap[1]), float(snap[2])),
                state.yaw_rad, ATTITUDE_RESPONSE, MAX_LEAD_M_S2)
            reference = TrackingReference((float(p[0]), float(p[1]), float(p[2])),
                                          (float(v[0]), float(v[1]), float(v[2])),
                                          (ff[0] + DRAG_PER_S * float(v_ahead[0]) - d[0],
                                           ff[1] + DRAG_PER_S * float(v_ahead[1]) - d[1],
                                           ff[2] - d[2]),
                                          yaw_rad=float(p[3]), yaw_rate_rad_s=float(v[3]))
            cmd = self._accel.update(t, state, reference)
        return rpyt(cmd)

    def _integrate(self, error: list[float], dt: float) -> None:
        """d <- d - Ki e dt on x and y (z is the thrust-gain estimator's), norm-clamped."""
        d = self._disturbance
        d[0] -= INTEGRAL_GAIN_PER_S3 * error[0] * dt
        d[1] -= INTEGRAL_GAIN_PER_S3 * error[1] * dt
        norm = math.hypot(d[0], d[1])
        if norm > MAX_INTEGRAL_M_S2:
            d[0] *= MAX_INTEGRAL_M_S2 / norm
            d[1] *= MAX_INTEGRAL_M_S2 / norm

    def _compensate(self, t: float, signals: Mapping[str, Any],
                    velocity: tuple[float, float, float]) -> tuple[float, float, float]:
        """The disturbance this tick's command makes up for: the integral's, plus (observing)
        the estimator's external acceleration less the drag the feed-forward already models,
        limited to :data:`MAX_DISTURBANCE_M_S2`; sets :attr:`overwhelmed`."""
        d = self._disturbance
        if not self.observe:
            self._compensated = (d[0], d[1], d[2])
            return self._compensated
        # the drag on the vehicle's own motion, through the estimator's filter (so that its
        # lag matches the estimate's: unfiltered, every acceleration of a move looked like a
        # push for a fifth of a second)
        f = self._drag_velocity
        f[0] += _ESTIMATOR_MIXING * (velocity[0] - f[0])
        f[1] += _ESTIMATOR_MIXING * (velocity[1] - f[1])
        ox = _estimate(signals, _OBSERVED[0]) + DRAG_PER_S * f[0]
        oy = _estimate(signals, _OBSERVED[1]) + DRAG_PER_S * f[1]
        observed = self._observed_m_s2 = math.hypot(ox, oy)
        if observed > MAX_DISTURBANCE_M_S2:
            if self._beyond_since is None:
                self._beyond_since = t
            self.overwhelmed = t - self._beyond_since >= OVERWHELMED_S
        else:
            self._beyond_since, self.overwhelmed = None, False
        # the part beyond the deadband, in the observed direction
        keep = max(0.0, observed - DEADBAND_M_S2) / observed if observed > 0.0 else 0.0
        cx, cy = d[0] + keep * ox, d[1] + keep * oy
        norm = math.hypot(cx, cy)
        if norm > MAX_DISTURBANCE_M_S2:
            cx *= MAX_DISTURBANCE_M_S2 / norm
            cy *= MAX_DISTURBANCE_M_S2 / norm
        self._compensated = (cx, cy, d[2])
        return self._compensated

    def _rates(self, t: float, signals: Mapping[str, Any]) -> tuple[float, float, float]:
        """Body rates from the change of roll, pitch and yaw since the last tick (the MPC's
        model state includes them; the acceleration controller ignores them)."""
        roll, pitch = float(signals["pose.roll"]), float(signals["pose.pitch"])
        yaw = float(signals["pose.yaw"])
        last, self._last = self._last, (t, roll, pitch, yaw)
        if last is None or t <= last[0]:
            return (0.0, 0.0, 0.0)
        dt = t - last[0]
        return body_rates_from_rpy_rates(roll, pitch, (
            (roll - last[1]) / dt, (pitch - last[2]) / dt,
            math.remainder(yaw - last[3], 2.0 * math.pi) / dt))

