"""``poke_grasp``: the poking grasp (paper III-C 2, aa §4.4), until the grip holds.

The arm holds the end-effector pose (``arm_x`` down, ``arm_z`` forward, in the arm frame) and
the vehicle flies a degree-9 reference to the stand-off (``x``, ``y``, ``z``: the vehicle's
centre relative to the package's marker, re-measured every camera frame, as ``visual_servo``)
and from there pokes: a one-sided sin⁴ offset of ``amplitude`` along (``poke_x``, ``poke_z``)
in the marker's frame (down by default), ``frequency`` pokes per second
(:func:`missionlang.control.poke.poke_offset`), after holding the stand-off for ``settle``.
So the magnetic pad lands on the package's mating plate again and again until the magnet
holds. With ``align`` the stand-off is corrected so that the end effector (from the joint
angles, the links and the pitch) is over the marker: the vehicle's own tracking error and the
arm's would otherwise add up to more than the plate's 2 cm tolerance.

The grip check is a debounce with a test: when ``gripper.engaged`` (the gripper's switch)
closes, the poke stops, the vehicle rises to ``lift`` above the stand-off and the arm lifts
the end effector by ``lift`` at once (the arm is much faster than the vehicle), the marker
frame frozen (an attached package would carry its marker up). A magnet that holds keeps the switch
closed while the pad leaves the plate; one that failed lets it open. ``grasped`` once the
switch has stayed closed for ``hold``; if it opens, the poke resumes. ``lost`` when the marker
has not been seen for ``lost_after`` while no grip is pending. A grip timeout is the
mission's (an ``after:`` edge), not the behavior's.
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
from missionlang_behaviors._flight import FLIGHT_READS, controller_param, flight_publishes
from missionlang_behaviors._manipulation import (
    ArmGeometry,
    FrameServo,
    MarkerTrack,
    ServoGoal,
    arm_params,
    lost_after_param,
    marker_id_of,
    marker_param,
    prepare_manipulation,
    servo_params,
)

#: The reference back to the stand-off when the switch closes or opens (s, mine). 0.5 s (the
#: earlier value) was needlessly quick for a lift of a few centimetres: following even a
#: centimetre's sideways correction that fast needs more tilt than an attitude responding at
#: 4 rad/s gives. Over 40 pick_place trials in the sim 0.5 s cost two pick retries (mean pick
#: time 7.28 s), 1 s none (6.78 s); the grip test itself is the arm's lift and 'hold'.
CHECK_DURATION_S = 1.0

_GOAL = servo_params(-0.51, 0.315, tolerance=0.05, dwell=0.0, min_duration=2.0)


class PokeGrasp(Behavior):
    """Poke the gripper onto the package's plate until the grip holds; ``grasped``, ``lost``."""

    name = "poke_grasp"
    summary = ("The poking grasp: a sin^4 poke from a stand-off relative to the package's "
               "marker until the gripper's switch holds through a lift; 'grasped', 'lost'.")
    params_schema = params_object({
        "marker": marker_param("The package's marker; absent: the 'target.id' signal "
                               "(select_package's)"),
        "x": _GOAL["x"], "y": _GOAL["y"], "z": _GOAL["z"], "yaw": _GOAL["yaw"],
        "speed": _GOAL["speed"], "min_duration": _GOAL["min_duration"],
        **arm_params(),
        "poke_x": {"description": "Poke direction in the marker's frame, forward part "
                              "(normalised with poke_z)", "type": "number", "minimum": -1.0,
                   "maximum": 1.0, "default": 0.0},
        "poke_z": {"description": "Poke direction in the marker's frame, up part (negative: "
                              "down onto the plate)", "type": "number", "minimum": -1.0,
                   "maximum": 1.0, "default": -1.0},
        "amplitude": quantity_param("m", "Poke amplitude (aa §7.2: 0.07 m)", default=0.07,
                                    exclusive_minimum=0.0, maximum=0.3),
        "frequency": quantity_param("Hz", "Pokes per second", default=0.4,
                                    exclusive_minimum=0.0, maximum=5.0),
        "settle": quantity_param("s", "How long to hold the stand-off (aligning the end "
                                 "effector over the marker) before the first poke",
                                 default=1.0, minimum=0.0, maximum=30.0),
        "hold": quantity_param("s", "How long the switch must stay closed, through the lift, "
                               "before 'grasped' (the original's grip_duration)", default=0.6,
                               exclusive_minimum=0.0, maximum=30.0),
        "lift": quantity_param("m", "How far the arm lifts the end effector (arm_x less this) "
                               "to test a grip", default=0.04, minimum=0.0, maximum=0.3),
        "confirm": {"description": "Test a grip by stopping the poke and lifting (a magnet "
                                   "that failed lets the switch open); false: the original's "
                                   "check, the switch closed for 'hold' while poking, which a "
                                   "failed attach can pass", "type": "boolean", "default": True},
        "lost_after": lost_after_param(2.0),
        "controller": controller_param(),
    })
    success_outcomes = ("grasped",)
    failure_outcomes = ("lost",)
    reads = (*FLIGHT_READS, "camera.detections", "target.id", "gripper.engaged",
             "arm.joint1", "arm.joint2")
    publishes = flight_publishes("poke_grasp")
    can_block = True  # pokes until the grip holds: the mission's grip timeout ends it
    needs = {"marker": "lost", "arm_power": None, "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._servo = FrameServo()
        self._params: Mapping[str, Any] = {}
        self._goal = ServoGoal(0.0, 0.0, 0.0, None)
        self._engaged_since: float | None = None
        self._last_t: float | None = None
        self._arm = ArmGeometry(0.30, 0.25, 0.10)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        p = self._params = params
        poke = (float(p["poke_x"]), 0.0, float(p["poke_z"]))
        if poke == (0.0, 0.0, 0.0):
            raise ValueError("poke_x and poke_z are both 0: the poke needs a direction")
        self._goal = ServoGoal.from_params(p)
        self._engaged_since = None
        self._last_t = None
        self._arm = ArmGeometry.from_params(p)
        self._servo = FrameServo()
        self._servo.begin(t, ctx.signals, MarkerTrack(marker_id_of(p), t),
                          self._goal, str(p["controller"]), float(p["speed"]),
                          float(p["min_duration"]), poke, float(p["amplitude"]),
                          float(p["frequency"]), float(p["settle"]))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        p, servo, signals = self._params, self._servo, ctx.signals
        track = servo.track
        assert track is not None
        engaged = bool(signals["gripper.engaged"])
        if not p["confirm"]:
            # The original's grip check (aa §4.4 monitorGrip): the switch closed for 'hold',
            # poking on, nothing lifted. A magnet that failed while the pad presses on the
            # plate passes it: the fault is found later, or not at all.
            if engaged and self._engaged_since is None:
                self._engaged_since = t
            elif not engaged:
                self._engaged_since = None
        elif engaged and self._engaged_since is None:
            # The switch closed: stop poking and lift, the marker frame frozen.
            self._engaged_since = t
            track.frozen = True
            g = self._goal
            servo.restart(t, signals, ServoGoal(g.dx, g.dy, g.dz + float(p["lift"]), g.yaw),
                          poke=False, min_duration_s=CHECK_DURATION_S)
        elif not engaged and self._engaged_since is not None:
            # It opened again: the magnet did not hold. Back to the stand-off and poke.
            self._engaged_since = None
            track.frozen = False
            servo.restart(t, signals, self._goal, poke=True, min_duration_s=CHECK_DURATION_S)
        if p["align"] and self._engaged_since is None and self._last_t is not None:
            servo.align(t, t - self._last_t, signals, 0.0, self._arm)
        self._last_t = t
        commands = servo.step(t, signals)
        lift = float(p["lift"]) if self._engaged_since is not None and p["confirm"] else 0.0
        commands["arm_cartesian"] = [float(p["arm_x"]) - lift, float(p["arm_z"])]
        status: Status | str = Status.RUNNING
        if self._engaged_since is not None:
            if t - self._engaged_since >= float(p["hold"]):
                status = "grasped"
        elif track.unseen_s(t) > float(p["lost_after"]):
            status = "lost"
        return StepResult(status, commands, servo.flight.estimates())
