"""What the manipulation and perception behaviors share: frames, tracks, references, loops.

Owns

* :class:`Frame` (a position and a heading in the mission frame, what goals are given in) and
  the two ways to get one from the signal table: :class:`MarkerTrack` (one marker of
  ``camera.detections``, low-pass filtered frame by frame, with the time it was last seen) and
  :class:`SurfaceTrack` (the least-squares plane of ``depth.points``: the region's centroid,
  its normal towards the vehicle, and the heading that faces it);
* :class:`ServoReference`, a degree-9 rest-to-rest reference over (x, y, z, yaw) whose goal may
  move while it is flown (the frame it is relative to is re-measured every camera frame), with
  an optional sin⁴ poke (:func:`missionlang.control.poke.poke_offset`) added after it ends;
* :class:`FrameServo`, a goal relative to a tracked frame flown with
  :class:`~missionlang_behaviors._flight.ReferenceFlight` (so with the flight behaviors'
  controllers and their estimates handed over), judged ``reached`` when the vehicle has stayed
  within tolerance of the goal, slow, for a dwell; and its end-effector alignment
  (:meth:`FrameServo.align`: integral action that moves the goal until the end effector, from
  the joint angles, the links and the pitch, :func:`end_effector`, is over its mark);
* :class:`ForceLoop`, the push and pull along a surface normal of ``press``,
  ``check_adhesion`` and ``release``: a velocity PI loop along the normal whose output is
  limited to a force (so against the wall it presses with that force, not with the position
  gain times an error), the acceleration controller holding the other axes;
* the params they share (marker ids, goal offsets, the arm pose and geometry, the lost
  timeout, the surface and the mass, ...).

Not a behavior (the leading underscore, no entry point). The planar simulation puts every
marker upright in the x-z plane, so a frame's heading is its yaw about z and goals are offsets
in the frame's heading-rotated axes: ``x`` forward (into the marker's face for a shelf label,
along +x for a package's top-face marker), ``z`` up.

Time comes only as ``t``; numpy and the reference code are imported when a behavior starts,
never when a mission compiles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from missionlang.behavior import quantity_param
from missionlang.control.acceleration import (
    AccelerationController,
    TrackingReference,
)
from missionlang.control.config import AccelerationControllerConfig
from missionlang_behaviors._flight import (
    ReferenceFlight,
    position,
    prepare_flight,
    rpyt,
    speed,
    vehicle_state,
)

if TYPE_CHECKING:
    from missionlang.control.trajectory import Sample

__all__ = [
    "prepare_manipulation",
    "ALIGN_GAIN_PER_S",
    "ArmGeometry",
    "CONTACT_ONSET_N",
    "FORCE_LOOP_GAINS",
    "FORCE_LOOP_KI_PER_S2",
    "FORCE_LOOP_KV_PER_S",
    "ForceLoop",
    "Frame",
    "FrameServo",
    "MARKER_FILTER_S",
    "MAX_ALIGN_M",
    "MAX_SURFACE_RESIDUAL_M",
    "MIN_SURFACE_POINTS",
    "MarkerTrack",
    "Plane",
    "Poke",
    "SURFACE_READS",
    "ServoGoal",
    "ServoReference",
    "SurfaceTrack",
    "arm_params",
    "contact_force",
    "end_effector",
    "find",
    "fit_surface",
    "frame_param",
    "lost_after_param",
    "marker_id_of",
    "marker_param",
    "same_cloud",
    "servo_params",
    "surface_direction",
    "surface_params",
    "surface_setup",
]

#: Time constant of the marker filter (s, mine): each new camera frame moves the estimate by
#: frame interval / this of the way (the original filters the tracked pose too, aa §4.4).
MARKER_FILTER_S = 0.3
#: A plane fit needs at least this many points (mine) ...
MIN_SURFACE_POINTS = 12
#: ... and an RMS residual below this (m, mine: the depth noise is a few mm at 1-2 m).
MAX_SURFACE_RESIDUAL_M = 0.03


# ------------------------------------------------------------------------ params

def marker_param(doc: str) -> dict[str, Any]:
    """A marker id (the world's ids are whole numbers)."""
    return {"description": doc, "type": "integer", "minimum": 0, "maximum": 1023}


def lost_after_param(default: float) -> dict[str, Any]:
    return quantity_param("s", "How long the marker (or surface) may go unseen before the "
                          "behavior fails with 'lost'", default=default, exclusive_minimum=0.0,
                          maximum=60.0)


def frame_param() -> dict[str, Any]:
    return {
        "description": "What the goal is relative to: 'marker', a camera marker (the 'marker' "
                       "param, else the 'target.id' that select_package published), or "
                       "'surface', the plane fitted to depth.points (its centroid, facing it)",
        "enum": ["marker", "surface"],
        "default": "marker",
    }


def servo_params(x: float, z: float, *, tolerance: float, dwell: float, min_duration: float
                 ) -> dict[str, dict[str, Any]]:
    """The goal (vehicle relative to the frame) and the flight of a frame servo."""
    return {
        "x": quantity_param("m", "Goal of the vehicle's centre relative to the frame, forward "
                            "(along the frame's heading; negative: in front of it)", default=x,
                            minimum=-5.0, maximum=5.0),
        "y": quantity_param("m", "Goal relative to the frame, to the left of its heading",
                            default=0.0, minimum=-5.0, maximum=5.0),
        "z": quantity_param("m", "Goal relative to the frame, up", default=z, minimum=-5.0,
                            maximum=5.0),
        "yaw": quantity_param("rad", "Heading relative to the frame's; absent: keep the "
                              "heading at the start", minimum=-2 * math.pi,
                              maximum=2 * math.pi),
        "speed": quantity_param("m/s", "Average speed of the reference to the goal (its peak "
                                "is 2.46 times it)", default=0.3, exclusive_minimum=0.0,
                                maximum=1.5),
        "min_duration": quantity_param("s", "Shortest duration of the reference to the goal",
                                       default=min_duration, minimum=0.1, maximum=120.0),
        "tolerance": quantity_param("m", "Distance from the goal within which it counts as "
                                    "reached", default=tolerance, exclusive_minimum=0.0,
                                    maximum=1.0),
        "velocity_tolerance": quantity_param("m/s", "Speed below which the vehicle counts as "
                                             "stopped", default=0.05, exclusive_minimum=0.0,
                                             maximum=2.0),
        "dwell": quantity_param("s", "How long the vehicle must stay within tolerance, slow, "
                                "before the goal counts as reached", default=dwell,
                                minimum=0.0, maximum=60.0),
    }


def marker_id_of(params: Mapping[str, Any]) -> int | None:
    """The ``marker`` param, or None: follow the target signal (:class:`MarkerTrack`)."""
    return int(params["marker"]) if "marker" in params else None


def _id_signal(signals: Mapping[str, Any], signal: str) -> int | None:
    value = signals.get(signal)
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0:
        return None
    return int(value)


# ------------------------------------------------------------------------ frames

@dataclass(frozen=True)
class Frame:
    """A position (m) and a heading (rad) in the mission frame."""

    x: float
    y: float
    z: float
    yaw: float

    def apply(self, dx: float, dy: float, dz: float) -> tuple[float, float, float]:
        """The point (dx, dy, dz) given in this frame's heading-rotated axes."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.x + c * dx - s * dy, self.y + s * dx + c * dy, self.z + dz)

    def rotate(self, dx: float, dy: float, dz: float) -> tuple[float, float, float]:
        """The direction (dx, dy, dz) of this frame in the mission frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c * dx - s * dy, s * dx + c * dy, dz)


def find(detections: Any, marker_id: int) -> Mapping[str, Any] | None:
    """The record of ``marker_id`` in a ``camera.detections`` value, or None."""
    for record in detections or ():
        if int(record["id"]) == marker_id:
            return record  # type: ignore[no-any-return]
    return None


class MarkerTrack:
    """One marker of ``camera.detections``: its frame, filtered over the camera frames (each
    new frame moves it by ``frame interval / MARKER_FILTER_S`` of the way), and when it was
    last seen (a held frame counts at its own time, ``t - age``).

    With ``follow``, the id is the signal ``signal``'s (``target.id``), read at every update:
    a behavior that starts in the tick ``select_package`` ends still sees the previous value
    (a behavior's signals join the table from the next tick on, docs/semantics.md S20), so a
    change of the signal starts the track afresh on the new marker. No value at the second
    update (a tick after the start) raises ValueError."""

    def __init__(self, marker_id: int | None, t: float, signal: str = "target.id") -> None:
        self.follow = marker_id is None
        self.marker_id = marker_id
        self.signal = signal
        self.frame: Frame | None = None
        self.last_seen_s = t  # never seen: the timer runs from the start
        self.frozen = False  # when set, new frames update last_seen_s but not the frame
        self._tries = 0

    def update(self, t: float, signals: Mapping[str, Any]) -> bool:
        """Fold this tick's detections in; True when a new frame of the marker arrived."""
        if self.follow:
            current = _id_signal(signals, self.signal)
            self._tries += 1
            if current is None:
                if self._tries > 1:
                    raise ValueError(f"no marker to servo to: give the 'marker' param, or run "
                                     f"select_package first so that '{self.signal}' is "
                                     "published")
                return False
            if current != self.marker_id:
                if self.marker_id is not None:  # the target changed: forget the old one
                    self.frame = None
                    self.last_seen_s = t
                self.marker_id = current
        if self.marker_id is None:  # (not reached: an id is given or was just read)
            return False
        record = find(signals.get("camera.detections"), self.marker_id)
        if record is None:
            return False
        seen = t - float(record.get("age", 0.0))
        if self.frame is not None and seen <= self.last_seen_s:
            return False  # the same frame, held
        measured = Frame(float(record["x"]), float(record["y"]), float(record["z"]),
                         float(record.get("yaw", 0.0)))
        previous, interval = self.frame, seen - self.last_seen_s
        self.last_seen_s = seen
        if self.frozen and previous is not None:
            return True
        if previous is None:
            self.frame = measured
        else:
            k = min(1.0, max(0.0, interval) / MARKER_FILTER_S)
            turn = math.remainder(measured.yaw - previous.yaw, 2 * math.pi)
            self.frame = Frame(previous.x + k * (measured.x - previous.x),
                               previous.y + k * (measured.y - previous.y),
                               previous.z + k * (measured.z - previous.z),
                               previous.yaw + k * turn)
        return True

    def unseen_s(self, t: float) -> float:
        return t - self.last_seen_s


@dataclass(frozen=True)
class Plane:
    """A least-squares plane of a point cloud in the mission frame: the centroid (m), the unit
    normal pointing towards the vehicle, the vehicle's distance from the plane (m) and the RMS
    orthogonal residual (m)."""

    centroid: tuple[float, float, float]
    normal: tuple[float, float, float]
    distance_m: float
    residual_m: float
    points: int

    def frame(self) -> Frame:
        """The surface frame: at the centroid, heading into the surface (against the normal)."""
        return Frame(*self.centroid, math.atan2(-self.normal[1], -self.normal[0]))


def prepare_manipulation(params: Mapping[str, Any]) -> None:
    """Behavior.prepare for the manipulation behaviors: the flight's modules
    (:func:`~missionlang_behaviors._flight.prepare_flight`), numpy, the poke reference and the
    plane fit, loaded before the first tick instead of on first use inside one."""
    import numpy  # noqa: F401

    import missionlang.control.poke  # noqa: F401
    import missionlang.control.trajectory  # noqa: F401
    import missionlang.sim.depth  # noqa: F401

    prepare_flight(params)


def fit_surface(points: Sequence[Mapping[str, Any]], here: Sequence[float],
                max_residual_m: float = MAX_SURFACE_RESIDUAL_M) -> Plane | None:
    """The plane of ``depth.points`` seen from ``here`` (the vehicle), or None when there are
    too few points, they are degenerate or the fit's RMS residual exceeds ``max_residual_m``."""
    if len(points) < MIN_SURFACE_POINTS:
        return None
    import numpy as np

    from missionlang.sim.depth import fit_plane

    cloud = np.array([[float(p["x"]), float(p["y"]), float(p["z"])] for p in points])
    origin = np.array([float(here[0]), float(here[1]), float(here[2])])
    try:
        # Relative to the vehicle, so fit_plane orients the normal towards it.
        normal, offset, residual = fit_plane(cloud - origin)
    except ValueError:
        return None
    if not math.isfinite(residual) or residual > max_residual_m:
        return None
    c = cloud.mean(axis=0)
    return Plane((float(c[0]), float(c[1]), float(c[2])),
                 (float(normal[0]), float(normal[1]), float(normal[2])), -float(offset),
                 float(residual), len(points))


class SurfaceTrack:
    """The surface of ``depth.points``: refitted on every new depth frame; the same interface
    as :class:`MarkerTrack` (``frame``, ``update``, ``unseen_s``, ``frozen``)."""

    def __init__(self, t: float) -> None:
        self.frame: Frame | None = None
        self.plane: Plane | None = None
        self.last_seen_s = t
        self.frozen = False
        self._last_cloud: Any = None

    def update(self, t: float, signals: Mapping[str, Any]) -> bool:
        cloud = signals.get("depth.points") or ()
        if not cloud or same_cloud(cloud, self._last_cloud):
            return False
        self._last_cloud = cloud
        plane = fit_surface(cloud, position(signals))
        if plane is None:
            return False
        self.last_seen_s = t
        self.plane = plane
        if not self.frozen or self.frame is None:
            self.frame = plane.frame()
        return True

    def unseen_s(self, t: float) -> float:
        return t - self.last_seen_s


def same_cloud(a: Sequence[Mapping[str, Any]], b: Sequence[Mapping[str, Any]] | None) -> bool:
    """Whether two ``depth.points`` values are the same (held) frame."""
    if b is None or len(a) != len(b):
        return False
    return a is b or (a[0] == b[0] and a[-1] == b[-1])


def surface_direction(signals: Mapping[str, Any]) -> tuple[float, float, float] | None:
    """The horizontal unit direction into the surface ``track_roi`` published (against its
    normal ``roi.normal_*``), or None when no surface has been tracked."""
    nx, ny = signals.get("roi.normal_x"), signals.get("roi.normal_y")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in (nx, ny)):
        return None
    norm = math.hypot(float(nx), float(ny))  # type: ignore[arg-type]
    if norm < 1e-6:
        return None
    return (-float(nx) / norm, -float(ny) / norm, 0.0)  # type: ignore[arg-type]


def end_effector(signals: Mapping[str, Any], link1_m: float, link2_m: float,
                 mount_down_m: float) -> tuple[float, float]:
    """The end effector's (x, z) in the mission frame from the joint angles ``arm.joint1``,
    ``arm.joint2`` (the arm frame's first axis down, the second forward, at level attitude),
    the links, the shoulder ``mount_down_m`` below the body's centre, and the pitch."""
    q1, q2 = float(signals["arm.joint1"]), float(signals["arm.joint2"])
    down = link1_m * math.cos(q1) + link2_m * math.cos(q1 + q2)
    forward = link1_m * math.sin(q1) + link2_m * math.sin(q1 + q2)
    up = -(mount_down_m + down)
    pitch = float(signals["pose.pitch"])  # nose down positive
    c, s = math.cos(pitch), math.sin(pitch)
    return (float(signals["pose.x"]) + forward * c + up * s,
            float(signals["pose.z"]) - forward * s + up * c)


# ------------------------------------------------------------------------ references

@dataclass(frozen=True)
class Poke:
    """The poke added after a :class:`ServoReference` ends: ``amplitude_m`` along the unit
    ``direction`` (mission frame), ``frequency_hz`` pokes per second (sin⁴, aa §4.4)."""

    direction: tuple[float, float, float]
    amplitude_m: float
    frequency_hz: float
    delay_s: float = 0.0  # after the reference's end


class ServoReference:
    """A degree-9 rest-to-rest reference over (x, y, z, yaw) from ``start`` to a goal that may
    move (:meth:`move_goal`: the tracked frame was measured again), then holding the goal, plus
    a sin⁴ poke after ``duration`` when ``poke`` is given. A moving goal shifts the reference
    by the goal's shift times the profile's progress, so the reference ends on the latest goal;
    its velocity and acceleration are those of the profile (the goal's own motion is small
    and is not differentiated). Time is relative to the reference's start."""

    def __init__(self, start: Sequence[float], goal: Sequence[float], duration_s: float,
                 poke: Poke | None = None) -> None:
        self._start = [float(v) for v in start]
        self._goal = [float(v) for v in goal]
        self._goal[3] = self._start[3] + math.remainder(self._goal[3] - self._start[3],
                                                        2 * math.pi)
        self._duration_s = max(float(duration_s), 1e-3)
        self._poke = poke

    @property
    def duration_s(self) -> float:
        return math.inf if self._poke is not None else self._duration_s

    @property
    def approach_s(self) -> float:
        """The length of the rest-to-rest part (the poke, if any, starts after it)."""
        return self._duration_s

    def goal(self) -> tuple[float, float, float]:
        return (self._goal[0], self._goal[1], self._goal[2])

    def move_goal(self, goal: Sequence[float]) -> None:
        yaw = self._goal[3] + math.remainder(float(goal[3]) - self._goal[3], 2 * math.pi)
        self._goal = [float(goal[0]), float(goal[1]), float(goal[2]), yaw]

    def sample(self, t: float) -> Sample:
        import numpy as np

        from missionlang.control.poke import poke_offset
        from missionlang.control.trajectory import profile

        T = self._duration_s
        tau = min(max(t / T, 0.0), 1.0)
        s0, s1, s2 = profile(tau, 0), profile(tau, 1) / T, profile(tau, 2) / (T * T)
        delta = [g - s for g, s in zip(self._goal, self._start, strict=True)]
        p = np.array([s + d * s0 for s, d in zip(self._start, delta, strict=True)])
        v = np.array([d * s1 for d in delta])
        a = np.array([d * s2 for d in delta])
        k = self._poke
        if k is not None and t > T + k.delay_s:
            tau = t - T - k.delay_s
            n = [poke_offset(tau, k.amplitude_m, k.frequency_hz, order) for order in (0, 1, 2)]
            for i in range(3):
                p[i] += k.direction[i] * n[0]
                v[i] += k.direction[i] * n[1]
                a[i] += k.direction[i] * n[2]
        return p, v, a

    def derivative(self, t: float, order: int) -> Any:
        """The ``order``-th time derivative (3 jerk, 4 snap; 1-4) at ``t``, exact: the
        profile's and the poke's (for the controller's feed-forward through the attitude's
        lag, :func:`missionlang.control.trajectory.jerk_and_snap`)."""
        import numpy as np

        from missionlang.control.poke import poke_offset
        from missionlang.control.trajectory import profile

        if order not in (1, 2, 3, 4):
            raise ValueError(f"order must be 1 to 4, got {order!r}")
        T = self._duration_s
        tau = min(max(t / T, 0.0), 1.0)
        s = profile(tau, order) / T ** order
        out = np.array([(g - b) * s for g, b in zip(self._goal, self._start, strict=True)])
        k = self._poke
        if k is not None and t > T + k.delay_s:
            n = poke_offset(t - T - k.delay_s, k.amplitude_m, k.frequency_hz, order)
            for i in range(3):
                out[i] += k.direction[i] * n
        return out


def _duration(start: Sequence[float], goal: Sequence[float], speed_m_s: float,
              min_duration_s: float) -> float:
    distance = math.dist(start[:3], goal[:3])
    return max(distance / speed_m_s, min_duration_s)


# ------------------------------------------------------------------------ servo

#: The end-effector alignment (mine): integral gain (1/s) and bound (m) of the correction.
ALIGN_GAIN_PER_S = 1.0
MAX_ALIGN_M = 0.08


@dataclass(frozen=True)
class ArmGeometry:
    """The arm's links and the shoulder's depth below the body's centre (m)."""

    link1_m: float
    link2_m: float
    mount_m: float

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> ArmGeometry:
        return cls(float(params["link1"]), float(params["link2"]), float(params["mount"]))


def arm_params() -> dict[str, dict[str, Any]]:
    """The arm pose to hold and the geometry for the end effector's position."""
    return {
        "arm_x": quantity_param("m", "End-effector pose to hold, arm frame: down from the "
                                "shoulder", default=0.18, minimum=-0.6, maximum=0.6),
        "arm_z": quantity_param("m", "End-effector pose to hold, arm frame: forward of the "
                                "shoulder", default=0.51, minimum=-0.6, maximum=0.6),
        "align": {"description": "Correct the goal so that the end effector, from the joint "
                                 "angles and the pitch, is where it should be over the marker "
                                 "(integral action on its horizontal error once the vehicle "
                                 "has reached the goal)",
                  "type": "boolean", "default": True},
        "link1": quantity_param("m", "Upper arm length, shoulder to elbow, for the "
                                "end-effector position", default=0.30, exclusive_minimum=0.0,
                                maximum=2.0),
        "link2": quantity_param("m", "Forearm length, elbow to the pad's centre",
                                default=0.25, exclusive_minimum=0.0, maximum=2.0),
        "mount": quantity_param("m", "How far below the body's centre the shoulder is",
                                default=0.10, minimum=-1.0, maximum=1.0),
    }


@dataclass(frozen=True)
class ServoGoal:
    """A goal relative to a frame: the offset (m, in the frame's heading-rotated axes) and the
    heading relative to the frame's (None: keep the heading the servo started with)."""

    dx: float
    dy: float
    dz: float
    yaw: float | None

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> ServoGoal:
        yaw = params.get("yaw")
        return cls(float(params["x"]), float(params["y"]), float(params["z"]),
                   None if yaw is None else float(yaw))


class FrameServo:
    """Fly to, and hold, a goal relative to a tracked frame (a marker or a surface).

    Until the frame has been seen the vehicle holds where it was; the first sighting starts a
    degree-9 reference to the goal, and every later camera (depth) frame moves the goal. The
    goal is ``reached`` once the reference has ended and the vehicle has stayed within
    ``tolerance`` of it and slower than ``velocity_tolerance`` for ``dwell``.
    """

    def __init__(self) -> None:
        self.flight = ReferenceFlight()
        self.track: MarkerTrack | SurfaceTrack | None = None
        self.reference: ServoReference | None = None
        self.goal = ServoGoal(0.0, 0.0, 0.0, None)
        self._yaw0 = 0.0
        self._speed = 0.3
        self._min_duration = 2.0
        self._amplitude = self._frequency = self._poke_delay = 0.0
        self._poke_local: tuple[float, float, float] | None = None
        self._flying = False  # the reference to the goal has started
        self._reference_t = 0.0  # when it started
        self._inside_since: float | None = None
        #: Added to the goal (m, mission frame): poke_grasp's end-effector correction.
        self.correction = [0.0, 0.0, 0.0]

    def begin(self, t: float, signals: Mapping[str, Any], track: MarkerTrack | SurfaceTrack,
              goal: ServoGoal, controller: str, speed_m_s: float, min_duration_s: float,
              poke_local: tuple[float, float, float] | None = None,
              amplitude_m: float = 0.0, frequency_hz: float = 0.0,
              poke_delay_s: float = 0.0) -> None:
        """Start: hold here until the frame is seen, then fly to ``goal`` (and poke along
        ``poke_local``, a direction in the frame's axes, if given)."""
        self.track, self.goal = track, goal
        self.correction = [0.0, 0.0, 0.0]
        self._yaw0 = float(signals["pose.yaw"])
        self._speed, self._min_duration = speed_m_s, min_duration_s
        self._poke_local = poke_local
        self._amplitude, self._frequency = amplitude_m, frequency_hz
        self._poke_delay = poke_delay_s
        self._flying = False
        self._inside_since = None
        here = [*position(signals), self._yaw0]
        self.reference = ServoReference(here, here, 1e-3)
        self.flight.begin(t, self.reference, controller, signals)
        track.update(t, signals)
        self._fly_if_seen(t, signals)

    def goal_pose(self) -> list[float] | None:
        """The goal (x, y, z, yaw) in the mission frame from the latest frame estimate."""
        assert self.track is not None
        frame = self.track.frame
        if frame is None:
            return None
        g = self.goal
        yaw = self._yaw0 if g.yaw is None else frame.yaw + g.yaw
        x, y, z = frame.apply(g.dx, g.dy, g.dz)
        c = self.correction
        return [x + c[0], y + c[1], z + c[2], yaw]

    def restart(self, t: float, signals: Mapping[str, Any], goal: ServoGoal,
                poke: bool, min_duration_s: float | None = None) -> None:
        """Fly a fresh reference from where the vehicle is to ``goal`` (poking after it if
        ``poke`` and a poke direction was given), keeping the flight's estimates."""
        self.goal = goal
        self._flying = False
        self._inside_since = None
        saved = self._poke_local
        if not poke:
            self._poke_local = None
        if min_duration_s is not None:
            self._min_duration = min_duration_s
        self._fly_if_seen(t, signals)
        self._poke_local = saved

    def _fly_if_seen(self, t: float, signals: Mapping[str, Any]) -> None:
        goal = self.goal_pose()
        if goal is None:
            return
        assert self.track is not None and self.track.frame is not None
        here = [*position(signals), float(signals["pose.yaw"])]
        poke = None
        if self._poke_local is not None:
            d = self.track.frame.rotate(*self._poke_local)
            norm = math.sqrt(sum(c * c for c in d)) or 1.0
            poke = Poke((d[0] / norm, d[1] / norm, d[2] / norm), self._amplitude,
                        self._frequency, self._poke_delay)
        self.reference = ServoReference(
            here, goal, _duration(here, goal, self._speed, self._min_duration), poke)
        self.flight.retarget(t, self.reference)
        self._reference_t = t
        self._flying = True

    def step(self, t: float, signals: Mapping[str, Any]) -> dict[str, Any]:
        """Fold in this tick's sensing and return the ``rpyt`` command."""
        assert self.track is not None and self.reference is not None
        if self.track.update(t, signals) and not self._flying:
            self._fly_if_seen(t, signals)
        elif self._flying and not self.track.frozen:
            goal = self.goal_pose()
            assert goal is not None
            self.reference.move_goal(goal)
        return self.flight.command(t, signals)

    def align(self, t: float, dt: float, signals: Mapping[str, Any], dx: float,
              arm: ArmGeometry) -> None:
        """Integral action on the end effector's horizontal offset from the frame's point
        ``dx`` ahead of it: the goal moves by ``ALIGN_GAIN_PER_S`` times the offset per
        second, up to ``MAX_ALIGN_M``, once the reference to the goal has ended."""
        frame = self.track.frame if self.track is not None else None
        if frame is None or dt <= 0.0 or not self.approached(t):
            return
        target = frame.apply(dx, 0.0, 0.0)[0]
        x, _ = end_effector(signals, arm.link1_m, arm.link2_m, arm.mount_m)
        c = self.correction
        c[0] = max(-MAX_ALIGN_M, min(MAX_ALIGN_M, c[0] + ALIGN_GAIN_PER_S * (target - x) * dt))

    def approached(self, t: float) -> bool:
        """Whether the reference to the goal has ended (the poke, if any, has begun)."""
        assert self.reference is not None
        return self._flying and t - self._reference_t >= self.reference.approach_s

    def reached(self, t: float, signals: Mapping[str, Any], tolerance_m: float,
                velocity_tolerance_m_s: float, dwell_s: float) -> bool:
        """Whether the goal counts as reached at ``t`` (call once per tick, after step)."""
        assert self.reference is not None
        if not self.approached(t):
            self._inside_since = None
            return False
        inside = (math.dist(position(signals), self.reference.goal()) <= tolerance_m
                  and speed(signals) <= velocity_tolerance_m_s)
        if not inside:
            self._inside_since = None
            return False
        if self._inside_since is None:
            self._inside_since = t
        return t - self._inside_since >= dwell_s


# ------------------------------------------------------------------------ force loop

#: The gains of the acceleration controller in the force loop (holding the axes across the
#: surface normal; along it the loop sets the acceleration): the flight behaviors' earlier
#: gains (mine), kept when the flight gains were stiffened. With the stiffer flight gains
#: (Kp 2 / 6, Kd 3.5 / 5) check_adhesion ended "detached" in the sensor-placement chain of
#: tests/test_behaviors_manipulation.py.
FORCE_LOOP_GAINS = AccelerationControllerConfig(
    position_gain_xy_per_s2=1.0, position_gain_z_per_s2=1.0, velocity_gain_xy_per_s=2.5,
    velocity_gain_z_per_s=2.5, max_feedback_acc_m_s2=2.0)
#: The velocity PI loop along the surface normal of ``press`` / ``check_adhesion`` (mine):
#: proportional gain (1/s) and integral gain (1/s^2). In contact the velocity error stays,
#: so the integral brings the push up to its force limit in a second or two.
FORCE_LOOP_KV_PER_S = 2.5
FORCE_LOOP_KI_PER_S2 = 8.0
#: The force loop's integral builds up only while the contact force holds the vehicle back by
#: more than this (N, mine: above the estimate's noise in free flight, 0.1-0.2 N).
CONTACT_ONSET_N = 0.5


#: Along the force loop's direction, a speed this far beyond the one asked for (either way)
#: means free motion, not a contact (m/s).
FREE_MOTION_M_S = 0.05


class ForceLoop:
    """Move along the unit horizontal ``direction`` at ``speed_m_s`` (negative: away from it)
    with the acceleration along it limited to ``force_n / mass_kg``; hold the other axes at
    the start point (``z`` overrides its height). Along the direction it is a velocity PI loop
    whose integral only builds up while the contact-force estimate shows the vehicle held back
    (beyond :data:`CONTACT_ONSET_N` against the motion) and saturates at the limit, so in free
    flight it moves at the speed and against an obstacle it pushes (or pulls) with the limited
    force. ``initial_n`` is a force along the direction to start from, ramped down to zero over
    ``ramp_s`` (a pull-back after a press then turns the vehicle's lean round gently: with the
    payload stuck to the wall the vehicle pivots about it, and a sudden change of attitude
    would load the bond). The commands go through the acceleration controller with the flight
    behaviors' gains, as ``rpyt``."""

    def __init__(self) -> None:
        self._controller = AccelerationController(FORCE_LOOP_GAINS)
        self.direction = (1.0, 0.0, 0.0)
        self._hold = (0.0, 0.0, 0.0)
        self._yaw = 0.0
        self._speed = 0.0
        self._limit = 0.0
        self._mass = 1.0
        self._integral = 0.0
        self._initial = 0.0
        self._ramp_s = 0.0
        self._t0 = 0.0
        self._last_t: float | None = None
        self.start_position = (0.0, 0.0, 0.0)

    def begin(self, t: float, signals: Mapping[str, Any], direction: Sequence[float],
              speed_m_s: float, force_n: float, mass_kg: float, z: float | None = None,
              initial_n: float = 0.0, ramp_s: float = 0.0) -> None:
        norm = math.hypot(float(direction[0]), float(direction[1])) or 1.0
        self.direction = (float(direction[0]) / norm, float(direction[1]) / norm, 0.0)
        here = position(signals)
        self.start_position = here
        self._hold = (here[0], here[1], here[2] if z is None else float(z))
        self._yaw = float(signals["pose.yaw"])
        self._speed = float(speed_m_s)
        self._mass = float(mass_kg)
        self._limit = float(force_n) / self._mass
        self._integral = 0.0
        self._initial, self._ramp_s, self._t0 = float(initial_n) / self._mass, ramp_s, t
        self._last_t = None

    def travelled(self, signals: Mapping[str, Any]) -> float:
        """How far the vehicle has moved along the direction since the start (m)."""
        here = position(signals)
        return sum((here[i] - self.start_position[i]) * self.direction[i] for i in range(3))

    def command(self, t: float, signals: Mapping[str, Any], force_n: float) -> dict[str, Any]:
        """This tick's ``rpyt``; ``force_n`` is the contact-force estimate along the
        direction (:func:`contact_force`)."""
        d = self.direction
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        state = vehicle_state(signals)
        v_along = sum(state.velocity_m_s[i] * d[i] for i in range(3))
        error = self._speed - v_along
        sign = 1.0 if self._speed >= 0.0 else -1.0
        held_back = sign * force_n < -CONTACT_ONSET_N
        grow = sign * FORCE_LOOP_KI_PER_S2 * error * dt
        if grow > 0.0 and not held_back:
            grow = 0.0
        forward = sign * v_along  # the speed along the motion asked for
        if forward < -FREE_MOTION_M_S or forward > abs(self._speed) + FREE_MOTION_M_S:
            # Pushed back, or moving faster than asked: nothing to press against. A push (a
            # person, a gust) reads as the wall pushing back, and an integral built against it
            # would slam the vehicle into the wall once it stops (found by the fault matrix).
            self._integral = 0.0
            grow = 0.0
        self._integral = min(self._limit, max(0.0, self._integral + grow))
        push = sign * self._integral + FORCE_LOOP_KV_PER_S * error
        push = max(-self._limit, min(self._limit, push))
        if self._ramp_s > 0.0:
            push += self._initial * max(0.0, 1.0 - (t - self._t0) / self._ramp_s)
        # Along d: no position or velocity feedback (the reference moves with the vehicle);
        # across it: hold the start point.
        p = state.position_m
        ref_p = [self._hold[i] + d[i] * sum((p[j] - self._hold[j]) * d[j] for j in range(3))
                 for i in range(3)]
        ref_v = [d[i] * v_along for i in range(3)]
        reference = TrackingReference((ref_p[0], ref_p[1], ref_p[2]),
                                      (ref_v[0], ref_v[1], ref_v[2]),
                                      (d[0] * push, d[1] * push, 0.0), yaw_rad=self._yaw)
        return rpyt(self._controller.update(t, state, reference))


# ------------------------------------------------------------------------ surface params

def surface_params() -> dict[str, dict[str, Any]]:
    """Where ``press`` and ``check_adhesion`` find the surface and hold their height."""
    return {
        "x": quantity_param("m", "The surface's x, when no surface has been tracked: push "
                            "towards it (absent, and no roi.*: along the heading)",
                            minimum=-100.0, maximum=100.0),
        "z": quantity_param("m", "Height to hold; absent: the height at the start",
                            minimum=0.0, maximum=100.0),
        "mass": quantity_param("kg", "The vehicle's mass with its arm and payload, to turn "
                               "the force limit into an acceleration", default=3.2,
                               exclusive_minimum=0.0, maximum=100.0),
    }


SURFACE_READS: tuple[str, ...] = (
    "roi.normal_x", "roi.normal_y", "estimator.contact_force.x", "estimator.contact_force.y")


def surface_setup(params: Mapping[str, Any], signals: Mapping[str, Any]
                  ) -> tuple[tuple[float, float, float], float | None]:
    """The unit direction into the surface (the tracked region's, ``roi.normal_*``, first, else
    towards ``x``, else along the heading) and the height to hold (None: the current one)."""
    direction = surface_direction(signals)
    z: float | None = float(params["z"]) if "z" in params else None
    if direction is None and "x" in params:
        sign = 1.0 if float(params["x"]) >= float(signals["pose.x"]) else -1.0
        direction = (sign, 0.0, 0.0)
    elif direction is None:
        yaw = float(signals["pose.yaw"])
        direction = (math.cos(yaw), math.sin(yaw), 0.0)
    return direction, z


def contact_force(signals: Mapping[str, Any], direction: Sequence[float]) -> float:
    """The contact-force estimate along ``direction`` (N): negative while the vehicle pushes
    on a surface ahead, positive while something holds it back from behind it."""
    return (float(signals["estimator.contact_force.x"]) * direction[0]
            + float(signals["estimator.contact_force.y"]) * direction[1])
