"""The kinematic adapter's sensors in a sim world: the nose camera's marker detections and the
depth sensor's points of the wall's region of interest, as the sim publishes them.

The camera is :class:`~missionlang.adapters.kinematic.camera.MarkerCamera`, the sim's analytic
camera model in pure Python; the depth sensor is the sim's own
(:class:`missionlang.sim.depth.DepthSensor`), fed with this adapter's poses. The mounting, the
markers and the frame logic repeat the sim adapter's (whose module imports pymunk): a
640 x 480 camera with a 60 deg lens, 25 cm ahead of and 5 cm below the body centre, tilted
30 deg down, 10 frames per second, held between frames (each record's ``age``); each package's
5 cm marker on its top face (read from the -x side), each slot's 10 cm marker on a label 8 cm
above its board facing -x, the home pad's 10 cm marker on the ground 70 cm ahead of the start.
The world's ``frame_drop_probability`` and ``marker_loss_probability`` (a lost marker stays
lost for 1 s) are drawn per frame from the seed in the sim's order. The depth sensor looks
along the body's x axis from the camera's place, at 5 frames per second, at most 200 points
(evenly thinned), in the mission frame. Unlike the sim's, the camera turns with roll and yaw too
(the sim's is planar); at the missions' zero roll and yaw the poses are the sim's.

numpy is imported with this module (the depth sensor), which the adapter imports when it is
built with a sim world.
"""

from __future__ import annotations

import math
import random
from typing import Any

import numpy as np
import numpy.typing as npt

from missionlang.adapters.kinematic.camera import CameraPose, MarkerCamera, MarkerSpec, look_at
from missionlang.adapters.kinematic.scene import Scene
from missionlang.adapters.kinematic.vehicle import rotation_columns
from missionlang.sim.camera import Rectangle
from missionlang.sim.camera import look_at as look_at_array
from missionlang.sim.depth import DepthSensor
from missionlang.sim.world import World

__all__ = ["Perception"]

CAMERA_SIZE_PX = (640, 480)
CAMERA_FOV_RAD = math.radians(60.0)
CAMERA_TILT_RAD = math.radians(30.0)
CAMERA_MOUNT_M = (0.25, -0.05)  # body forward, up
CAMERA_RATE_HZ = 10.0
PACKAGE_MARKER_M = 0.05
SLOT_MARKER_M = 0.10
SLOT_LABEL_HEIGHT_M = 0.08
PAD_AHEAD_M = 0.70
PAD_MARKER_M = 0.10
PAD_THICKNESS_M = 0.002
MARKER_LOSS_S = 1.0
DEPTH_RATE_HZ = 5.0
DEPTH_MAX_POINTS = 200
ROI_WIDTH_M = 0.4
CAMERA_SEED_SALT = 0x43414D45  # the sim's, so the same seed draws the same drop-outs


# A package's top-face marker, read from the -x side: its x axis world -y, y world +x, z up; a
# slot's label facing -x: x world -y, y up, z world -x (the sim's).
_TOP_FACE = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
_FRONT_FACE = ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0))
_FRONT_FACE_POSE = np.eye(4)
_FRONT_FACE_POSE[:3, :3] = np.column_stack(_FRONT_FACE)


class Perception:
    """The camera and the depth sensor of a sim world (module docstring)."""

    def __init__(self, world: World, scene: Scene, seed: int) -> None:
        self.world = world
        self.scene = scene
        self.seed = seed
        w, h = CAMERA_SIZE_PX
        self.camera = MarkerCamera(w, h, CAMERA_FOV_RAD, seed)
        self.depth = DepthSensor(seed=seed) if world.wall is not None else None
        self._roi = self._roi_rectangle()
        self._fixed = self._fixed_markers()
        p = world.faults.marker_loss_probability
        self._loss_per_frame = 1.0 - (1.0 - p) ** (1.0 / CAMERA_RATE_HZ) if p < 1.0 else 1.0
        self.reset()

    def reset(self) -> None:
        self._rng = random.Random(self.seed ^ CAMERA_SEED_SALT)
        self.camera.reset()
        self._frame = -1
        self._frame_t = 0.0
        self._detections: tuple[dict[str, Any], ...] = ()
        self._lost_until: dict[int, float] = {}
        self._markers: dict[str, MarkerSpec] = {}
        self._depth_frame = -1
        self._depth_points: tuple[dict[str, float], ...] = ()
        self.frames_dropped = 0
        self.marker_dropouts = 0

    # ------------------------------------------------------------------ markers
    def _fixed_markers(self) -> list[MarkerSpec]:
        out: list[MarkerSpec] = []
        start = self.world.start
        if start.pad_marker_id is not None:
            out.append((start.pad_marker_id, PAD_MARKER_M,
                        (start.x_m + PAD_AHEAD_M, 0.0, PAD_THICKNESS_M), *_TOP_FACE))
        if self.world.shelf is not None:
            for slot in self.world.shelf.slots:
                out.append((slot.marker_id, SLOT_MARKER_M,
                            (slot.x_m, 0.0, slot.z_m + SLOT_LABEL_HEIGHT_M), *_FRONT_FACE))
        return out

    def markers(self) -> list[MarkerSpec]:
        """Every package's marker where its body is now (the same tuple while it does not
        move, so the camera's visibility holds), then the fixed ones."""
        out = []
        for body in self.scene.packages:
            if body.marker_id is None:
                continue
            x, z = body.top()
            cached = self._markers.get(body.name)
            if cached is None or cached[2] != (x, 0.0, z):
                cached = (body.marker_id, PACKAGE_MARKER_M, (x, 0.0, z), *_TOP_FACE)
                self._markers[body.name] = cached
            out.append(cached)
        return out + self._fixed

    # ------------------------------------------------------------------ poses
    @staticmethod
    def _axes(p: list[float], attitude: tuple[float, float, float]
              ) -> tuple[tuple[float, float, float], tuple[float, ...], tuple[float, ...]]:
        ex, ez = rotation_columns(*attitude)
        f, u = CAMERA_MOUNT_M
        eye = (p[0] + f * ex[0] + u * ez[0], p[1] + f * ex[1] + u * ez[1],
               p[2] + f * ex[2] + u * ez[2])
        return eye, ex, ez

    def camera_pose(self, p: list[float], attitude: tuple[float, float, float]) -> CameraPose:
        """The nose camera: forward along the body x, tilted down."""
        eye, ex, ez = self._axes(p, attitude)
        c, s = math.cos(CAMERA_TILT_RAD), math.sin(CAMERA_TILT_RAD)
        forward = (c * ex[0] - s * ez[0], c * ex[1] - s * ez[1], c * ex[2] - s * ez[2])
        up = (s * ex[0] + c * ez[0], s * ex[1] + c * ez[1], s * ex[2] + c * ez[2])
        return look_at(eye, forward, up)

    def depth_pose(self, p: list[float], attitude: tuple[float, float, float]
                   ) -> npt.NDArray[np.float64]:
        """``T_W_D`` of the depth sensor: beside the camera, looking along the body x."""
        eye, ex, ez = self._axes(p, attitude)
        e = np.array(eye)
        return look_at_array(e, e + np.array(ex), np.array(ez))

    # ------------------------------------------------------------------ frames
    def detections(self, t: float, p: list[float], attitude: tuple[float, float, float]
                   ) -> tuple[dict[str, Any], ...]:
        """``camera.detections`` at ``t``: the frame due at ``t`` or the last one, the
        records' ``age`` set."""
        records = self._camera_frame(t, p, attitude)
        if records and t != self._frame_t:
            age = t - self._frame_t
            records = tuple({**d, "age": age} for d in records)
        return records

    def _camera_frame(self, t: float, p: list[float], attitude: tuple[float, float, float]
                      ) -> tuple[dict[str, Any], ...]:
        frame = math.floor(t * CAMERA_RATE_HZ + 1e-9)
        if frame == self._frame:
            return self._detections
        self._frame = frame
        rng = self._rng
        if rng.random() < self.world.faults.frame_drop_probability:
            self.frames_dropped += 1
            return self._detections
        self._frame_t = t
        records = []
        for marker_id, (x, y, z), x_axis, distance in self.camera.detect(
                self.camera_pose(p, attitude), self.markers()):
            until = self._lost_until.get(marker_id)
            if until is None or t >= until:
                if rng.random() < self._loss_per_frame:
                    self._lost_until[marker_id] = until = t + MARKER_LOSS_S
                    self.marker_dropouts += 1
            if until is not None and t < until:
                continue
            records.append({
                "id": marker_id, "x": x, "y": y, "z": z,
                # The markers' x axis is world -y when they are square to the plane;
                # yaw is its heading from there (0 for every marker of a level world).
                "yaw": _wrap(math.atan2(x_axis[1], x_axis[0]) + math.pi / 2),
                "distance": distance, "age": 0.0})
        self._detections = tuple(records)
        return self._detections

    def _roi_rectangle(self) -> Rectangle | None:
        wall = self.world.wall
        if wall is None:
            return None
        pose = _FRONT_FACE_POSE.copy()
        pose[:3, 3] = (wall.x_m, 0.0, (wall.roi.z_min_m + wall.roi.z_max_m) / 2)
        return Rectangle(pose, ROI_WIDTH_M, wall.roi.z_max_m - wall.roi.z_min_m)

    def depth_points(self, t: float, p: list[float], attitude: tuple[float, float, float]
                     ) -> tuple[dict[str, float], ...]:
        """``depth.points``: the frame due at ``t`` (5 Hz) or the last one."""
        if self.depth is None or self._roi is None:
            return ()
        frame = math.floor(t * DEPTH_RATE_HZ + 1e-9)
        if frame == self._depth_frame:
            return self._depth_points
        self._depth_frame = frame
        pose = self.depth_pose(p, attitude)
        points_c = self.depth.measure(t, self._roi, pose)
        if len(points_c) > DEPTH_MAX_POINTS:
            points_c = points_c[::math.ceil(len(points_c) / DEPTH_MAX_POINTS)]
        points_w = points_c @ pose[:3, :3].T + pose[:3, 3]
        self._depth_points = tuple({"x": float(q[0]), "y": float(q[1]), "z": float(q[2])}
                                   for q in points_w)
        return self._depth_points


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi
