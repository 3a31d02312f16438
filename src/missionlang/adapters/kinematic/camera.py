"""The kinematic adapter's marker camera: the sim's analytic camera model in pure Python.

The tests are :class:`missionlang.sim.camera.AnalyticCamera`'s, with its limits
(:class:`~missionlang.sim.camera.AnalyticNoise` defaults): a marker is detected when its centre
is 0.1-5 m away, all four corners of its black square are in front of the camera and inside
the image, it faces the camera within 75 deg, its shortest projected edge is at least 10 px,
and the lines of sight from the eye to its centre and corners are not blocked by another
marker's printed sheet (the black square and a one-bit white margin: 8/6 of the side; a marker
wins a depth tie within 1 mm). A pinhole camera of the sim's intrinsics
(``PinholeIntrinsics.from_fov``: square pixels, principal point at the image centre, pixel
centres at integer coordinates). A detection is the true pose with noise: 2 mm per axis on the
position in the camera frame, a rotation vector of 0.01 rad per axis on the orientation, drawn
from ``random.Random`` seeded from the adapter's seed (the sim draws its own from numpy
streams: the same model, other numbers).

Markers are plain tuples (id, side, centre, x, y, z axes in the mission frame). Visibility is
kept while neither the camera pose nor the markers change (a vehicle standing on the ground
draws only the noise). Pure Python: a frame of a handful of markers costs tens of
microseconds, a tenth of the numpy camera's.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

__all__ = ["CameraPose", "Detection", "MarkerCamera", "MarkerSpec"]

Vec = tuple[float, float, float]
#: (marker id, side of the black square (m), centre, its x, y and z axes in the mission frame)
MarkerSpec = tuple[int, float, Vec, Vec, Vec, Vec]
#: (eye, image x (right), image y (down), optical axis), in the mission frame
CameraPose = tuple[Vec, Vec, Vec, Vec]
#: (marker id, position in the mission frame, the marker's x axis there, distance)
Detection = tuple[int, Vec, Vec, float]

POSITION_NOISE_M = 0.002  # AnalyticNoise.position_noise_m
ORIENTATION_NOISE_RAD = 0.01  # AnalyticNoise.orientation_noise_rad
MIN_RANGE_M, MAX_RANGE_M = 0.1, 5.0  # AnalyticNoise.min_range_m, max_range_m
MAX_VIEW_ANGLE_RAD = math.radians(75.0)  # AnalyticNoise.max_view_angle_rad
MIN_SIDE_PX = 10.0  # AnalyticNoise.min_side_px
SHEET_PER_SIDE = 8.0 / 6.0  # the printed sheet: 6 bits of square and a bit of margin each side
DEPTH_TIE_M = 1e-3
_COS_MAX = math.cos(MAX_VIEW_ANGLE_RAD)
_NOISE_SEED_SALT = 0x4E4F4953


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a: Vec) -> Vec:
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def look_at(eye: Vec, forward: Vec, up: Vec) -> CameraPose:
    """The camera at ``eye`` looking along ``forward``, image x to the right and image y down
    with respect to ``up`` (the sim's ``look_at``: x = z cross up, y = z cross x)."""
    z = _unit(forward)
    x = _unit(_cross(z, up))
    return (eye, x, _cross(z, x), z)


class MarkerCamera:
    """A pinhole camera of ``width_px`` x ``height_px`` and ``horizontal_fov_rad`` that
    detects markers (module docstring)."""

    def __init__(self, width_px: int, height_px: int, horizontal_fov_rad: float,
                 seed: int) -> None:
        self.f = (width_px / 2.0) / math.tan(horizontal_fov_rad / 2.0)
        self.cx, self.cy = (width_px - 1) / 2.0, (height_px - 1) / 2.0
        self.u_max, self.v_max = width_px - 0.5, height_px - 0.5
        self.seed = seed
        self.reset()

    def reset(self) -> None:
        self._rng = random.Random(self.seed ^ _NOISE_SEED_SALT)
        self._cache: tuple[CameraPose, list[MarkerSpec], list[tuple[MarkerSpec, Vec]]] | None \
            = None

    def detect(self, pose: CameraPose, markers: list[MarkerSpec]) -> list[Detection]:
        """The markers seen from ``pose``, sorted by id, with noise."""
        cached = self._cache
        if cached is not None and cached[0] == pose and len(cached[1]) == len(markers) \
                and all(a is b for a, b in zip(cached[1], markers, strict=True)):
            seen = cached[2]
        else:
            seen = self._visible(pose, markers)
            self._cache = (pose, list(markers), seen)
        eye, cx, cy, cz = pose
        gauss, sp, so = self._rng.gauss, POSITION_NOISE_M, ORIENTATION_NOISE_RAD
        out = []
        for marker, centre_c in sorted(seen, key=lambda s: s[0][0]):
            n0, n1, n2 = gauss(0.0, sp), gauss(0.0, sp), gauss(0.0, sp)
            r = (gauss(0.0, so), gauss(0.0, so), gauss(0.0, so))
            t = (centre_c[0] + n0, centre_c[1] + n1, centre_c[2] + n2)
            # the translation back to the mission frame: eye + R_wc t
            p = tuple(eye[i] + cx[i] * t[0] + cy[i] * t[1] + cz[i] * t[2] for i in range(3))
            x_axis = _rotated(marker[3], r, (cx, cy, cz))
            out.append((marker[0], (p[0], p[1], p[2]), x_axis, math.sqrt(_dot(t, t))))
        return out

    def _visible(self, pose: CameraPose, markers: Sequence[MarkerSpec]
                 ) -> list[tuple[MarkerSpec, Vec]]:
        eye, cx, cy, cz = pose
        f, u0, v0, u_max, v_max = self.f, self.cx, self.cy, self.u_max, self.v_max

        def to_camera(p: Vec) -> Vec:
            d = _sub(p, eye)
            return (_dot(d, cx), _dot(d, cy), _dot(d, cz))

        candidates = []
        for m in markers:
            _, side, centre, mx, my, mz = m
            c = to_camera(centre)
            d = math.sqrt(_dot(c, c))
            if not MIN_RANGE_M <= d <= MAX_RANGE_M:
                continue
            # facing the camera: the marker's normal against the line of sight
            facing = -_dot(mz, _sub(centre, eye)) / d
            if facing < _COS_MAX:
                continue
            h = side / 2.0
            pixels = []
            for a, b in ((-h, h), (h, h), (h, -h), (-h, -h)):  # ArUco's corner order
                corner = (centre[0] + a * mx[0] + b * my[0], centre[1] + a * mx[1] + b * my[1],
                          centre[2] + a * mx[2] + b * my[2])
                x, y, z = to_camera(corner)
                if z <= 1e-6:
                    break
                u, v = f * x / z + u0, f * y / z + v0
                if not (-0.5 <= u <= u_max and -0.5 <= v <= v_max):
                    break
                pixels.append((u, v, corner))
            else:
                edges = [math.hypot(pixels[k][0] - pixels[k - 1][0],
                                    pixels[k][1] - pixels[k - 1][1]) for k in range(4)]
                if min(edges) >= MIN_SIDE_PX:
                    candidates.append((m, c, [centre] + [p[2] for p in pixels]))
        return [(m, c) for m, c, targets in candidates
                if not self._occluded(eye, m, targets, markers)]

    @staticmethod
    def _occluded(eye: Vec, marker: MarkerSpec, targets: list[Vec],
                  markers: Sequence[MarkerSpec]) -> bool:
        """Whether another marker's sheet blocks a line of sight from ``eye`` to one of
        ``targets`` (the marker's centre and corners)."""
        centre = marker[2]
        axis = _sub(centre, eye)
        length2 = _dot(axis, axis)
        reach = marker[1] * math.sqrt(0.5)  # the black square's half diagonal
        for other in markers:
            if other is marker:
                continue
            _, side, sc, sx, sy, sn = other
            half = side * SHEET_PER_SIDE / 2.0
            # A blocking point lies on the sheet (within its half diagonal of its centre) and
            # on a sight line (within ``reach`` of the segment to the centre): a sheet farther
            # than both from that segment cannot block.
            w = _sub(sc, eye)
            s = max(0.0, min(1.0, _dot(w, axis) / length2))
            gap = _sub(w, (axis[0] * s, axis[1] * s, axis[2] * s))
            if math.sqrt(_dot(gap, gap)) > half * math.sqrt(2.0) + reach + 1e-9:
                continue
            for target in targets:
                ray = _sub(target, eye)
                denom = _dot(ray, sn)
                if abs(denom) < 1e-12:
                    continue
                k = _dot(w, sn) / denom  # where along the sight line it meets the sheet's plane
                if not 0.0 < k < 1.0:
                    continue
                hit = (eye[0] + k * ray[0] - sc[0], eye[1] + k * ray[1] - sc[1],
                       eye[2] + k * ray[2] - sc[2])
                if abs(_dot(hit, sx)) <= half and abs(_dot(hit, sy)) <= half:
                    reach_t = math.sqrt(_dot(ray, ray))
                    if k * reach_t < reach_t - DEPTH_TIE_M:
                        return True
        return False


def _rotated(v: Vec, rotvec: Vec, camera_axes: tuple[Vec, Vec, Vec]) -> Vec:
    """``v`` (mission frame) turned by ``rotvec`` given in the camera frame (Rodrigues)."""
    cx, cy, cz = camera_axes
    k = tuple(rotvec[0] * cx[i] + rotvec[1] * cy[i] + rotvec[2] * cz[i] for i in range(3))
    angle = math.sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2])
    if angle < 1e-15:
        return v
    k = (k[0] / angle, k[1] / angle, k[2] / angle)
    c, s = math.cos(angle), math.sin(angle)
    kv = _cross(k, v)
    kd = _dot(k, v) * (1.0 - c)
    return (v[0] * c + kv[0] * s + k[0] * kd, v[1] * c + kv[1] * s + k[1] * kd,
            v[2] * c + kv[2] * s + k[2] * kd)
