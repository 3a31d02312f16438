"""``arm``: the manipulator's commands: fold, right-angle fold, a Cartesian pose, power.

The original's arm board took FOLD_ARM, RIGHT_ARM, POWER_ON / POWER_OFF and end-effector
poses (aa §9.3), and its arm states finished when the arm reported the command done (aa §4.4).
Here, with the joint angles ``arm.joint1``/``arm.joint2`` (q1 from the arm frame's first axis,
straight down at level attitude; q2 of the forearm from the upper arm; counter-clockwise
positive, towards the vehicle's nose):

* ``fold``: q = (pi/2, -(pi - 0.05)): the upper arm forward along the body, the forearm folded
  back onto it (the elbow's limit), above the landing gear's feet, for take-off and landing;
* ``right_angle``: q = (pi/2, -pi/2): the upper arm forward, the forearm straight down, the
  original's right-angle fold that carries the gripper in front of and below the vehicle;

* ``stretch``: q = (pi/2, 0): both links forward along the body, level with the shoulder: how
  the sensor payload is held out in front for a press (sensor_place, after take-off);
all three driven by a proportional joint-velocity law (``arm_joint_velocity``, within the arm's
0.7 rad/s), ``done`` when both joints are within ``joint_tolerance``;

* ``pose``: the end effector to (``x``, ``z``) in the arm frame (origin at the shoulder, x
  down, z towards the nose at level attitude) with the platform's Cartesian arm controller
  (``arm_cartesian``, as the original's built-in pose controller, aa §6.5), ``done`` when the
  forward kinematics of the measured joints (link lengths ``link1``, ``link2``) is within
  ``tolerance``; ``unreachable`` at once when the point lies outside the arm's annulus;
* ``power_on`` / ``power_off``: ``arm_power``, ``done`` when ``arm.powered`` says so.

Moving an unpowered arm fails with ``unpowered`` (the original's "arm disabled" Abort); any
motion not done within ``timeout`` fails with ``timed_out``.

In the air (``autopilot.armed``) the behavior also holds the vehicle where the state began, with
the flight behaviors' controller (:class:`~missionlang_behaviors._flight.ReferenceFlight`), as
the original's UAV controller kept flying while its arm states ran: a fold before landing
must not leave the vehicle drifting on the last command of the state before. On the ground
(disarmed) it commands no flight at all.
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
    position,
    prepare_flight,
    reference_to,
)

if TYPE_CHECKING:  # numpy loads when a pose is asked for, not when a mission compiles
    from missionlang.control.arm import PlanarArm

#: Joint targets (q1, q2) in rad of the two folds.
FOLD_RAD = (math.pi / 2, -(math.pi - 0.05))
RIGHT_ANGLE_RAD = (math.pi / 2, -math.pi / 2)
STRETCH_RAD = (math.pi / 2, 0.0)
#: Gain of the joint-space law q_dot = K (q_target - q), clipped to the joint speed limit
#: (mine: a 0.5 s time constant, the Cartesian controller's, control/arm.py).
JOINT_GAIN_PER_S = 2.0
MAX_JOINT_SPEED_RAD_S = 0.7  # aa §7.1 "max joint velocity 0.7"
_HOLD: Mapping[str, Any] = {"arm_joint_velocity": [0.0, 0.0]}
#: The hover the behavior holds in the air: a reference that stays where the state began.
_HOLD_SPEED_M_S = 0.3
_HOLD_DURATION_S = 1.0
ACTIONS = ("fold", "right_angle", "stretch", "pose", "power_on", "power_off")
_JOINT_TARGETS = {"fold": FOLD_RAD, "right_angle": RIGHT_ANGLE_RAD, "stretch": STRETCH_RAD}


class Arm(Behavior):
    """Fold, right-angle fold, stretch, move the end effector to a pose, or power the arm on or
    off."""

    name = "arm"
    summary = ("The manipulator: fold, right-angle fold, an end-effector pose in the arm frame, "
               "power on or off; 'done' when the arm is there.")
    params_schema = params_object({
        "action": {"description": "What to do: 'fold' (for take-off and landing), "
                   "'right_angle' (forearm down, ready to grasp), 'stretch' (both links "
                   "forward, holding a payload out), 'pose' (end effector to x, z), "
                   "'power_on' or 'power_off'", "enum": list(ACTIONS), "default": "fold"},
        "x": quantity_param("m", "End-effector target along the arm frame's first axis "
                            "(down at level attitude, from the shoulder), for 'pose'",
                            default=0.35, minimum=-1.0, maximum=1.0),
        "z": quantity_param("m", "End-effector target along the arm frame's second axis "
                            "(towards the nose), for 'pose'", default=0.2, minimum=-1.0,
                            maximum=1.0),
        "tolerance": quantity_param("m", "End-effector distance from the target within which "
                                    "'pose' is done (aa §7.2 arm tolerance 0.02 m)",
                                    default=0.02, exclusive_minimum=0.0, maximum=0.5),
        "joint_tolerance": quantity_param("rad", "Joint-angle error within which a fold is "
                                          "done", default=0.05, exclusive_minimum=0.0,
                                          maximum=1.0),
        "link1": quantity_param("m", "Length of the upper arm, shoulder to elbow (the "
                                "table_shelf world's)", default=0.30, exclusive_minimum=0.0,
                                maximum=2.0),
        "link2": quantity_param("m", "Length of the forearm, elbow to end effector",
                                default=0.25, exclusive_minimum=0.0, maximum=2.0),
        "timeout": quantity_param("s", "How long the motion may take before failing with "
                                  "'timed_out'", default=10.0, exclusive_minimum=0.0,
                                  maximum=600.0),
    })
    success_outcomes = ("done",)
    failure_outcomes = ("unpowered", "unreachable", "timed_out")
    reads = ("arm.powered", "arm.joint1", "arm.joint2", "autopilot.armed", *FLIGHT_READS,
             *OBSERVED_READS)
    publishes = flight_publishes("arm")
    can_block = False
    needs = {"arm_power": "unpowered"}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        import missionlang.control.arm  # noqa: F401

        prepare_flight(params)

    def __init__(self) -> None:
        self._action = "fold"
        self._target = (0.0, 0.0)
        self._tolerance = 0.02
        self._arm: PlanarArm | None = None
        self._deadline_s = 0.0
        self._stopped = False
        self._flight: ReferenceFlight | None = None  # holding the vehicle, in the air

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._flight = None
        if ctx.signals.get("autopilot.armed") is True:
            here = position(ctx.signals)
            yaw = float(ctx.signals["pose.yaw"])
            self._flight = ReferenceFlight(observe=True)
            self._flight.begin(t, reference_to(here, yaw, here, yaw, _HOLD_SPEED_M_S,
                                               _HOLD_DURATION_S), "accel", ctx.signals)
        self._action = str(params["action"])
        self._deadline_s = t + float(params["timeout"])
        self._stopped = False
        if self._action == "pose":
            self._target = (float(params["x"]), float(params["z"]))
            self._tolerance = float(params["tolerance"])
            from missionlang.control.arm import ArmConfig, PlanarArm

            self._arm = PlanarArm(ArmConfig(link_lengths_m=(float(params["link1"]),
                                                            float(params["link2"]))))
        else:
            # power_on / power_off move nothing; their target is unused
            self._target = _JOINT_TARGETS.get(self._action, FOLD_RAD)
            self._tolerance = float(params["joint_tolerance"])

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        result = self._arm_step(ctx.signals, t)
        if self._flight is None:
            return result
        return StepResult(result.status, {**result.commands,
                                          **self._flight.command(t, ctx.signals)},
                          self._flight.estimates())

    def _arm_step(self, signals: Mapping[str, Any], t: float) -> StepResult:
        powered = bool(signals["arm.powered"])
        if self._action in ("power_on", "power_off"):
            wanted = self._action == "power_on"
            if powered == wanted:
                return StepResult("done")
            if t >= self._deadline_s:
                return StepResult("timed_out")
            return StepResult(Status.RUNNING, {"arm_power": wanted})
        if not powered:
            return StepResult("unpowered")
        q = (float(signals["arm.joint1"]), float(signals["arm.joint2"]))
        if self._action == "pose":
            assert self._arm is not None
            if not self._arm.is_reachable(self._target):
                return StepResult("unreachable")
            there = math.dist(self._arm.forward(q).tolist(), self._target) <= self._tolerance
            commands: dict[str, Any] = {"arm_cartesian": list(self._target)}
        else:
            errors = [self._target[i] - q[i] for i in range(2)]
            there = all(abs(e) <= self._tolerance for e in errors)
            commands = {"arm_joint_velocity": [
                max(-MAX_JOINT_SPEED_RAD_S, min(MAX_JOINT_SPEED_RAD_S, JOINT_GAIN_PER_S * e))
                for e in errors]}
        if there and self._action != "pose":
            # Stop the joints first and finish on the next tick: the commands of the tick
            # that ends the state are dropped when its transition fires, and a joint left
            # with a velocity would keep turning. A pose target is held by the platform.
            if self._stopped:
                return StepResult("done", _HOLD)
            self._stopped = True
            return StepResult(Status.RUNNING, _HOLD)
        self._stopped = False
        if there:
            return StepResult("done", commands)
        if t >= self._deadline_s:
            return StepResult("timed_out", commands)
        return StepResult(Status.RUNNING, commands)
