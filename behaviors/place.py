"""``place``: servo to the destination slot at the placing pose and release the package.

The goal is the vehicle's centre at (``x``, ``y``, ``z``) relative to the destination slot's
marker (the ``marker`` param, else the ``target.destination`` that ``select_package``
published), flown as ``visual_servo`` flies it, with the arm holding the end effector at
(``arm_x``, ``arm_z``) in the arm frame. The defaults put a package held under the pad (the
arm reaching 51 cm forward and 18 cm down) 2 cm above the shelf board, 4 cm behind the slot's
label marker, so it neither hides the label from the camera nor hangs off the board.

Once the vehicle has stayed within ``tolerance`` of the goal, slow, for ``dwell``, it commands
``gripper: release`` (the magnet's polarity flip pushes the package off the pad), holds for
``settle`` while the package drops onto the board, and ends with ``placed``. It releases only
a package it holds: ``dropped`` when the gripper's switch (``gripper.engaged``) has been open
for ``drop_after`` before the release (the package fell off the magnet on the way; a
``placed`` then would report a package on its slot that is on the floor). With ``align``
the goal is corrected so that the end effector (from the joint angles and the pitch) ends up
``pad_x`` ahead of the marker. ``lost`` when the slot's marker has not been seen for
``lost_after`` while the vehicle is still on its way to the goal; once there the (static)
slot's estimate is held, since close in the carried package's own marker sheet can hide the
label from the nose camera. The same happens on the way in when the label lies right behind
the carried package's marker as the camera sees it: approach from farther back or lower
(about 1 m in front of the label at the vehicle's goal height works). The original's
PlaceState had no edge for its Reset, so a visual-servoing failure there was swallowed
(aa §10.4); here it is an outcome the mission must route.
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
    end_effector,
    lost_after_param,
    marker_id_of,
    marker_param,
    prepare_manipulation,
    servo_params,
)


class Place(Behavior):
    """Servo to the slot's placing pose and release the gripper; ``placed``, ``lost``."""

    name = "place"
    summary = ("Servo to the placing pose relative to the destination slot's marker and "
               "release the gripper; 'placed', 'lost'.")
    params_schema = params_object({
        "marker": marker_param("The destination slot's marker; absent: the "
                               "'target.destination' signal (select_package's)"),
        **servo_params(-0.47, 0.315, tolerance=0.04, dwell=0.3, min_duration=2.0),
        **arm_params(),
        "pad_x": quantity_param("m", "Where the end effector goes relative to the slot's "
                                "marker, forward (what 'align' holds it to)", default=0.04,
                                minimum=-1.0, maximum=1.0),
        "pad_tolerance": quantity_param(
            "m", "With 'align', how far (horizontally) the end effector may be from its point "
            "pad_x ahead of the marker at the release", default=0.02, exclusive_minimum=0.0,
            maximum=0.5),
        "settle": quantity_param("s", "How long to hold after the release before 'placed'",
                                 default=0.3, minimum=0.0, maximum=30.0),
        "lost_after": lost_after_param(1.5),
        "drop_after": quantity_param("s", "How long the gripper's switch may be open before "
                                     "the release until the package counts as dropped",
                                     default=0.3, minimum=0.0, maximum=5.0),
        "controller": controller_param(),
    })
    success_outcomes = ("placed",)
    failure_outcomes = ("lost", "dropped")
    reads = (*FLIGHT_READS, "camera.detections", "target.destination", "gripper.engaged")
    publishes = flight_publishes("place")
    can_block = True
    needs = {"marker": "lost", "gripper": "dropped", "arm_power": None, "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._servo = FrameServo()
        self._params: Mapping[str, Any] = {}
        self._released_s: float | None = None
        self._last_t: float | None = None
        self._open_since: float | None = None  # the switch open, before the release
        self._arm = ArmGeometry(0.30, 0.25, 0.10)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        self._released_s = None
        self._last_t = None
        self._open_since = None
        self._arm = ArmGeometry.from_params(params)
        self._servo = FrameServo()
        slot = marker_id_of(params)
        self._servo.begin(t, ctx.signals, MarkerTrack(slot, t, "target.destination"),
                          ServoGoal.from_params(params), str(params["controller"]),
                          float(params["speed"]), float(params["min_duration"]))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        p, servo, signals = self._params, self._servo, ctx.signals
        if p["align"] and self._released_s is None and self._last_t is not None:
            servo.align(t, t - self._last_t, signals, float(p["pad_x"]), self._arm)
        self._last_t = t
        commands = servo.step(t, signals)
        commands["arm_cartesian"] = [float(p["arm_x"]), float(p["arm_z"])]
        status: Status | str = Status.RUNNING
        assert servo.track is not None
        holding = signals.get("gripper.engaged") is True
        if self._released_s is None:
            self._open_since = None if holding else (
                t if self._open_since is None else self._open_since)
        if self._released_s is not None:
            if t - self._released_s >= float(p["settle"]):
                status = "placed"
        elif self._open_since is not None and t - self._open_since >= float(p["drop_after"]):
            status = "dropped"
        elif servo.track.unseen_s(t) > float(p["lost_after"]) and not servo.approached(t):
            status = "lost"
        elif not holding:
            pass  # the switch is open: no release until it closes again or counts as dropped
        elif servo.reached(t, signals, float(p["tolerance"]), float(p["velocity_tolerance"]),
                           float(p["dwell"])) and self._pad_on_point(signals):
            self._released_s = t
            servo.track.frozen = True  # the package leaving the pad must not move the goal
            commands["gripper"] = "release"
            if float(p["settle"]) == 0.0:
                status = "placed"
        return StepResult(status, commands, servo.flight.estimates())

    def _pad_on_point(self, signals: Mapping[str, Any]) -> bool:
        """With ``align``: the end effector (joints, pitch, pose) is within ``pad_tolerance``
        of its point ``pad_x`` ahead of the slot's marker. The vehicle's own tolerance is not
        enough: under a lasting tail wind it held its goal while the pad, tilted with it,
        was 2.6 cm behind, and the package released there tipped off the board's back edge
        while the run reported done (fault matrix, seed 2)."""
        p = self._params
        frame = self._servo.track.frame if self._servo.track is not None else None
        if not p["align"] or frame is None:
            return True
        target = frame.apply(float(p["pad_x"]), 0.0, 0.0)[0]
        x, _ = end_effector(signals, self._arm.link1_m, self._arm.link2_m, self._arm.mount_m)
        return abs(x - target) <= float(p["pad_tolerance"])
