"""``visual_servo``: fly to, and hold, a goal pose relative to a marker (or the tracked surface).

The goal is the vehicle's centre at (``x``, ``y``, ``z``) in the frame of the marker the camera
sees (``camera.detections``, in the mission frame; the frame's axes are the world's turned by
the marker's heading) and the heading ``yaw`` relative to the marker's. The marker is the
``marker`` param, or the ``target.id`` that ``select_package`` published. With
``frame: surface`` the goal is relative to the plane fitted to ``depth.points`` instead (its
centroid, heading into it: ``x: -0.8 m`` is 80 cm in front of the wall).

The behavior holds where it is until the marker is seen, then flies a degree-9 reference to
the goal with ``controller`` (the flight behaviors' :class:`ReferenceFlight`); every new camera
frame re-measures the marker (low-pass filtered) and moves the goal, so it keeps holding the
goal relative to a marker that moves. ``reached`` once the vehicle has stayed within
``tolerance`` of the goal, slower than ``velocity_tolerance``, for ``dwell``; ``lost`` when the
marker has not been seen for ``lost_after`` (a fix of the original, whose visual-servoing
states could sit on a critical controller: aa §10.4). ``hold: true`` never ends with
``reached``: it keeps servoing until the mission leaves the state (or the marker is lost).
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
)
from missionlang_behaviors._flight import FLIGHT_READS, controller_param, flight_publishes
from missionlang_behaviors._manipulation import (
    FrameServo,
    MarkerTrack,
    ServoGoal,
    SurfaceTrack,
    frame_param,
    lost_after_param,
    marker_id_of,
    marker_param,
    prepare_manipulation,
    servo_params,
)


class VisualServo(Behavior):
    """Hold a goal relative to a marker (or the surface); ``reached``, ``lost``."""

    name = "visual_servo"
    summary = ("Fly to and hold a goal pose relative to a marker (or the depth sensor's "
               "surface); 'reached' when there, 'lost' when it goes unseen.")
    params_schema = params_object({
        "frame": frame_param(),
        "marker": marker_param("The marker to servo to; absent: the signal 'target' names "
                               "(select_package's)"),
        "target": {"description": "Without 'marker': which of select_package's signals names "
                                  "the marker: 'id', the package (target.id), or "
                                  "'destination', its slot (target.destination)",
                   "enum": ["id", "destination"], "default": "id"},
        **servo_params(-0.6, 0.35, tolerance=0.05, dwell=0.5, min_duration=2.0),
        "lost_after": lost_after_param(1.5),
        "hold": {"description": "Keep servoing after the goal is reached (never 'reached'; "
                                "the mission leaves the state by another edge)",
                 "type": "boolean", "default": False},
        "controller": controller_param(),
    })
    success_outcomes = ("reached",)
    failure_outcomes = ("lost",)
    reads = (*FLIGHT_READS, "camera.detections", "depth.points", "target.id",
             "target.destination")
    publishes = flight_publishes("visual_servo")
    can_block = True  # with hold: true
    needs = {"marker": "lost", "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_manipulation(params)

    def __init__(self) -> None:
        self._servo = FrameServo()
        self._params: Mapping[str, Any] = {}

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        signals = ctx.signals
        track: MarkerTrack | SurfaceTrack
        if params["frame"] == "surface":
            track = SurfaceTrack(t)
        else:
            signal = f"target.{params['target']}"
            track = MarkerTrack(marker_id_of(params), t, signal)
        self._servo = FrameServo()
        self._servo.begin(t, signals, track, ServoGoal.from_params(params),
                          str(params["controller"]), float(params["speed"]),
                          float(params["min_duration"]))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        p, servo, signals = self._params, self._servo, ctx.signals
        commands = servo.step(t, signals)
        status: Status | str = Status.RUNNING
        assert servo.track is not None
        if servo.track.unseen_s(t) > float(p["lost_after"]):
            status = "lost"
        elif servo.reached(t, signals, float(p["tolerance"]), float(p["velocity_tolerance"]),
                           float(p["dwell"])) and not p["hold"]:
            status = "reached"
        return StepResult(status, commands, servo.flight.estimates())
