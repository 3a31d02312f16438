"""The simulated camera: a pinhole model and marker detections in two modes behind one interface.

Owns the pinhole intrinsics (:class:`PinholeIntrinsics`, from a resolution and a field of view),
the scene primitives a camera looks at (:class:`Marker`, a square fiducial; :class:`Rectangle`,
a planar occluder or region), and :class:`Camera` with its one call
``detect(t_s, markers, camera_pose) -> list[MarkerDetection]``, implemented by

* :class:`AnalyticCamera`: projects the true pose with seeded Gaussian noise, checks field of
  view, range, viewing angle, apparent size and occlusion (ray tests against rectangles and the
  other markers), and drops detections with a probability;
* :class:`RenderedCamera`: draws a greyscale image of the scene (real ``cv2.aruco`` markers
  warped by the camera projection, z-buffered, with seeded pixel noise), then runs
  ``cv2.aruco.ArucoDetector`` and ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)`` on it.

Frames (the conventions of :mod:`missionlang.control.visual_servo`; ``T_a_b`` maps coordinates
in frame b to frame a):

* **W**, world (z up). ``camera_pose`` is ``T_W_C``; a marker's ``pose`` is ``T_W_K``.
* **C**, the camera's optical frame: x right, y down, z along the optical axis (OpenCV's).
* **K**, a marker as the tracker reports it (OpenCV ArUco's): origin at the centre of the black
  square, x to the marker's right, y up the face, z out of the printed face towards a viewer.
  A detection's pose is ``T_C_K``; :func:`missionlang.control.visual_servo.marker_in_vehicle_frame`
  takes it as ``marker_in_camera``.
* Image: pixel centres at integer coordinates (OpenCV's), u right, v down; no lens distortion.
  Corners are in ArUco order: top-left, top-right, bottom-right, bottom-left of the marker
  (K-frame corners (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2)).

Determinism: the noise of one call is drawn from ``SeedSequence([seed, t_us, ...])`` (``t_us``
is ``t_s`` rounded to microseconds; the analytic camera adds the marker id), so a seed, a time
and a scene give the same detections whatever was called before.

Imports numpy at module level and cv2 only inside :class:`RenderedCamera` (lazily). Must not
import pymunk, the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "ARUCO_DICTIONARY",
    "MARKER_MARGIN_BITS",
    "AnalyticCamera",
    "AnalyticNoise",
    "Camera",
    "Marker",
    "MarkerDetection",
    "PinholeIntrinsics",
    "Rectangle",
    "RenderedCamera",
    "look_at",
    "marker_corners_in_marker_frame",
]

Vec = npt.NDArray[np.float64]
Mat = npt.NDArray[np.float64]

#: The ArUco dictionary the rendered camera prints and decodes (ids 0-49).
ARUCO_DICTIONARY = "DICT_4X4_50"
_DICTIONARY_SIZE = 50
_MARKER_BITS = 4 + 2  # 4 data bits and a one-bit black border across the black square
#: White quiet zone printed around the black square, in bits (a bit is side_m / 6): the paper
#: a marker is printed on is side_m * (6 + 2 * MARKER_MARGIN_BITS) / 6 wide. It is drawn by the
#: rendered camera and occludes other things in both modes.
MARKER_MARGIN_BITS = 1
#: A marker wins a depth tie within this distance (it is printed on the surface it is on).
_DEPTH_TIE_M = 1e-3
#: px: the rendered camera draws and searches the box around the decodable markers widened by
#: this much: more than half the detector's largest adaptive-threshold window (23 px, OpenCV's
#: default adaptiveThreshWinSizeMax), so each marker's neighbourhood is the full frame's.
_DETECT_MARGIN_PX = 16


# ----------------------------------------------------------------------------- geometry

def _matrix(name: str, value: Any, shape: tuple[int, ...]) -> Mat:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers of shape {shape}") from None
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


_EYE3 = np.eye(3)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def _rigid(name: str, value: Any) -> Mat:
    # Called for every pose the camera sees, every frame: plain max/abs checks, not allclose.
    t = _matrix(name, value, (4, 4))
    r = t[:3, :3]
    det = float(r[0, 0] * (r[1, 1] * r[2, 2] - r[1, 2] * r[2, 1])
                - r[0, 1] * (r[1, 0] * r[2, 2] - r[1, 2] * r[2, 0])
                + r[0, 2] * (r[1, 0] * r[2, 1] - r[1, 1] * r[2, 0]))
    if (float(np.abs(r.T @ r - _EYE3).max()) > 1e-6 or det < 0.0
            or float(np.abs(t[3] - _LAST_ROW).max()) > 1e-8):
        raise ValueError(f"{name} must be a rigid transform (rotation and translation)")
    return t


def _dot(a: Mat, b: Mat) -> Mat:
    """Dot products along the last axis, broadcast over the others, as ``matmul`` of
    (1 x 3) @ (3 x 1) stacks: the same dot (summation order and rounding) as ``a @ b`` on two
    1-D vectors, so batched tests round like the per-vector ones."""
    return (a[..., None, :] @ b[..., :, None])[..., 0, 0]


def _invert(t: Mat) -> Mat:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _non_negative(name: str, value: float) -> float:
    if isinstance(value, bool) or not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def _stream(*words: int) -> np.random.Generator:
    """The generator of ``SeedSequence([w0, w1, ...])``, the same stream, made a quarter
    faster (once per detection): a uint32 array is one word per entry, as each int below 2³²
    is in a list, and skips the list's per-item conversion."""
    if max(words) < 2**32 and min(words) >= 0:
        return np.random.default_rng(np.array(words, dtype=np.uint32))
    return np.random.default_rng(np.random.SeedSequence(list(words)))


def _time_us(t_s: float) -> int:
    if isinstance(t_s, bool) or not math.isfinite(t_s) or t_s < 0.0:
        raise ValueError(f"t_s must be a finite time >= 0, got {t_s!r}")
    return int(round(t_s * 1e6))


def _cross(a: Mat, b: Mat) -> Mat:
    """The cross product of two 3-vectors: ``np.cross``'s arithmetic (each component
    ``a_i b_j - a_j b_i``) on Python floats, without its generic broadcasting set-up, which
    costs ten times more than the products for one pair."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def look_at(eye_m: Any, target_m: Any, up: Any = (0.0, 0.0, 1.0)) -> Mat:
    """``T_W_C`` of a camera at ``eye_m`` whose optical axis (C's z) points at ``target_m``,
    image x to the right and image y down with respect to the world direction ``up``."""
    eye = _matrix("eye_m", eye_m, (3,))
    z = _matrix("target_m", target_m, (3,)) - eye
    length = np.linalg.norm(z)
    if length < 1e-12:
        raise ValueError("target_m must differ from eye_m")
    z /= length
    x = _cross(z, _matrix("up", up, (3,)))
    length = np.linalg.norm(x)
    if length < 1e-9:
        raise ValueError("up must not be parallel to the viewing direction")
    x /= length
    t = np.eye(4)
    t[:3, 0] = x
    t[:3, 1] = _cross(z, x)
    t[:3, 2] = z
    t[:3, 3] = eye
    return t


@dataclass(frozen=True)
class PinholeIntrinsics:
    """A distortion-free pinhole camera: square pixels, principal point at the image centre."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 2:
                raise ValueError(f"{name} must be an integer >= 2, got {value!r}")
        for name in ("fx_px", "fy_px"):
            _positive(name, getattr(self, name))
        for name in ("cx_px", "cy_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")

    @classmethod
    def from_fov(cls, width_px: int, height_px: int, horizontal_fov_rad: float
                 ) -> PinholeIntrinsics:
        """Intrinsics of a resolution and a horizontal field of view (square pixels)."""
        fov = _positive("horizontal_fov_rad", horizontal_fov_rad)
        if fov >= math.pi:
            raise ValueError(f"horizontal_fov_rad must be < pi, got {fov!r}")
        f = (width_px / 2.0) / math.tan(fov / 2.0)
        return cls(width_px, height_px, f, f, (width_px - 1) / 2.0, (height_px - 1) / 2.0)

    @property
    def matrix(self) -> Mat:
        """The 3 x 3 camera matrix K."""
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px],
                         [0.0, 0.0, 1.0]])

    @property
    def vertical_fov_rad(self) -> float:
        return 2.0 * math.atan((self.height_px / 2.0) / self.fy_px)

    def project(self, points_c_m: Any) -> Mat:
        """Pixel coordinates (N x 2) of camera-frame points (N x 3, z > 0)."""
        p = np.asarray(points_c_m, dtype=np.float64).reshape(-1, 3)
        return np.column_stack([self.fx_px * p[:, 0] / p[:, 2] + self.cx_px,
                                self.fy_px * p[:, 1] / p[:, 2] + self.cy_px])

    def in_image(self, pixels: Any) -> bool:
        """Whether every pixel coordinate lies inside the image."""
        px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        return bool(np.all((px[:, 0] >= -0.5) & (px[:, 0] <= self.width_px - 0.5)
                           & (px[:, 1] >= -0.5) & (px[:, 1] <= self.height_px - 0.5)))


@dataclass(frozen=True)
class Rectangle:
    """A planar rectangle in the world: ``pose`` (``T_W_R``, 4 x 4) puts its centre at the
    origin of R, ``width_m`` along R's x, ``height_m`` along R's y; R's z is its normal (the
    face a depth sensor sees; occlusion is two-sided)."""

    pose: Mat
    width_m: float
    height_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose", _rigid("Rectangle.pose", self.pose))
        _positive("Rectangle.width_m", self.width_m)
        _positive("Rectangle.height_m", self.height_m)

    def corners_m(self) -> Mat:
        """World corners (4 x 3), in the order (-w, +h), (+w, +h), (+w, -h), (-w, -h) / 2."""
        hw, hh = self.width_m / 2.0, self.height_m / 2.0
        local = np.array([[-hw, hh, 0.0], [hw, hh, 0.0], [hw, -hh, 0.0], [-hw, -hh, 0.0]])
        return local @ self.pose[:3, :3].T + self.pose[:3, 3]


def marker_corners_in_marker_frame(side_m: float) -> Mat:
    """The four corners of a marker's black square in K, in ArUco order (4 x 3)."""
    h = side_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True)
class Marker:
    """A square fiducial in the world: ``marker_id``, the side of its black square, and its
    pose ``T_W_K`` (see the module docstring for K)."""

    marker_id: int
    side_m: float
    pose: Mat

    def __post_init__(self) -> None:
        if isinstance(self.marker_id, bool) or not isinstance(self.marker_id, int) \
                or self.marker_id < 0:
            raise ValueError(f"Marker.marker_id must be an integer >= 0, got {self.marker_id!r}")
        _positive("Marker.side_m", self.side_m)
        object.__setattr__(self, "pose", _rigid("Marker.pose", self.pose))

    # Derived geometry is cached on the (frozen) marker: the cameras ask for it every frame,
    # and building it validated ``pose`` again each time. ``pose`` is the marker's own copy.
    @cached_property
    def paper(self) -> Rectangle:
        """The printed sheet: the black square and its white quiet zone."""
        paper_m = self.side_m * (_MARKER_BITS + 2 * MARKER_MARGIN_BITS) / _MARKER_BITS
        return Rectangle(self.pose, paper_m, paper_m)

    @cached_property
    def paper_half_m(self) -> tuple[float, float]:
        """Half the sheet's (width, height)."""
        return self.paper.width_m / 2.0, self.paper.height_m / 2.0

    @cached_property
    def corners_k(self) -> Mat:
        """The black square's corners in K (4 x 3, ArUco order)."""
        return marker_corners_in_marker_frame(self.side_m)

    @cached_property
    def sight_targets_w(self) -> Mat:
        """The points a line of sight must reach for a detection: the centre and the four
        corners, in the world (5 x 3)."""
        return np.vstack([self.pose[:3, 3],
                          self.corners_k @ self.pose[:3, :3].T + self.pose[:3, 3]])


@dataclass(frozen=True)
class MarkerDetection:
    """One detected marker: its id, its pose in the camera frame (``T_C_K`` as a rotation and a
    translation), its image corners (4 x 2, ArUco order) and the time of the frame."""

    marker_id: int
    rotation_c_k: Mat
    translation_c_k_m: Mat
    corners_px: Mat
    t_s: float = 0.0

    @property
    def transform_c_k(self) -> Mat:
        """``T_C_K`` as a 4 x 4 transform (visual_servo's ``marker_in_camera``)."""
        t = np.eye(4)
        t[:3, :3] = self.rotation_c_k
        t[:3, 3] = self.translation_c_k_m
        return t

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(self.translation_c_k_m))


def _check_markers(markers: Sequence[Marker]) -> list[Marker]:
    out = list(markers)
    for m in out:
        if not isinstance(m, Marker):
            raise ValueError(f"markers must be Marker objects, got {m!r}")
    ids = [m.marker_id for m in out]
    if len(set(ids)) != len(ids):
        raise ValueError(f"marker ids must be unique, got {sorted(ids)}")
    return out


def _rotations_from_vectors(rotvecs: Mat) -> Mat:
    """Rodrigues' formula for each row of ``rotvecs`` (axis * angle; k x 3 -> k x 3 x 3):
    I + sin(a) K + (1 - cos(a)) K², the identity for a zero vector. Each matrix is the one of
    the one-vector form (the angle's norm as the 1-D dot, ``math`` sine and cosine, the
    products on the stack), for a frame's detections at once."""
    angles = np.sqrt(_dot(rotvecs, rotvecs))
    small = angles < 1e-15
    axes = rotvecs / np.where(small, 1.0, angles)[:, None]
    k0, k1, k2 = axes[:, 0], axes[:, 1], axes[:, 2]
    zero = np.zeros_like(k0)
    kx = np.stack([zero, -k2, k1, k2, zero, -k0, -k1, k0, zero], axis=1).reshape(-1, 3, 3)
    sines = np.array([math.sin(a) for a in angles.tolist()])
    one_minus_cosines = np.array([1.0 - math.cos(a) for a in angles.tolist()])
    out = _EYE3 + sines[:, None, None] * kx + one_minus_cosines[:, None, None] * (kx @ kx)
    out[small] = _EYE3
    return out


# ----------------------------------------------------------------------------- the interface

class Camera(ABC):
    """A camera that reports marker detections. ``occluders`` are the scene's fixed planar
    rectangles (walls, shelves, the vehicle's own parts); markers also occlude one another."""

    def __init__(self, intrinsics: PinholeIntrinsics, *, seed: int = 0,
                 occluders: Sequence[Rectangle] = ()) -> None:
        if not isinstance(intrinsics, PinholeIntrinsics):
            raise ValueError(f"intrinsics must be PinholeIntrinsics, got {intrinsics!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        self.intrinsics = intrinsics
        self.seed = seed
        self.occluders: tuple[Rectangle, ...] = tuple(occluders)
        for rect in self.occluders:
            if not isinstance(rect, Rectangle):
                raise ValueError(f"occluders must be Rectangle objects, got {rect!r}")

    @abstractmethod
    def detect(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> list[MarkerDetection]:
        """The markers seen at time ``t_s`` from ``camera_pose`` (``T_W_C``), sorted by id."""


# ----------------------------------------------------------------------------- analytic mode

@dataclass(frozen=True)
class AnalyticNoise:
    """Noise and limits of :class:`AnalyticCamera` (mine: typical of ArUco at 0.5-2 m)."""

    position_noise_m: float = 0.002  # per-axis std of T_C_K's translation
    orientation_noise_rad: float = 0.01  # per-axis std of a rotation-vector perturbation
    dropout_probability: float = 0.0  # each visible marker is missed with this probability
    min_range_m: float = 0.1
    max_range_m: float = 5.0
    max_view_angle_rad: float = math.radians(75.0)  # marker normal vs. line of sight
    min_side_px: float = 10.0  # shortest projected edge an ArUco detector still decodes

    def __post_init__(self) -> None:
        for name in ("position_noise_m", "orientation_noise_rad", "min_range_m", "min_side_px"):
            _non_negative(name, getattr(self, name))
        _positive("max_range_m", self.max_range_m)
        _positive("max_view_angle_rad", self.max_view_angle_rad)
        p = self.dropout_probability
        if isinstance(p, bool) or not math.isfinite(p) or not 0.0 <= p <= 1.0:
            raise ValueError(f"dropout_probability must be in [0, 1], got {p!r}")
        if self.min_range_m >= self.max_range_m:
            raise ValueError("min_range_m must be < max_range_m")


class AnalyticCamera(Camera):
    """Detections from geometry: the true ``T_C_K`` with seeded noise, for every marker that
    is in range, wholly in the image and in front of the camera, faces it within
    ``max_view_angle_rad``, appears at least ``min_side_px`` large, and has a clear line of
    sight to its centre and four corners; each such marker drops out with
    ``dropout_probability``."""

    def __init__(self, intrinsics: PinholeIntrinsics, *, seed: int = 0,
                 occluders: Sequence[Rectangle] = (), noise: AnalyticNoise | None = None
                 ) -> None:
        super().__init__(intrinsics, seed=seed, occluders=occluders)
        self.noise = noise if noise is not None else AnalyticNoise()
        self._occluder_cache: tuple[tuple[Rectangle, ...], Mat, Mat] | None = None
        self._pixel_cache: tuple[PinholeIntrinsics, Mat, Mat, Mat] | None = None

    def visible(self, marker: Marker, markers: Sequence[Marker], camera_pose: Mat) -> bool:
        """The noise-free visibility test (field of view, range, angle, size, occlusion) of
        ``marker`` among ``markers`` (which occlude it; ``marker`` itself is skipped)."""
        scene = [marker, *(m for m in markers if m is not marker)]
        t_w_c = np.asarray(camera_pose, dtype=np.float64)
        return bool(self._visible_mask(scene, t_w_c, _invert(t_w_c))[0][0])

    def _visible_mask(self, scene: Sequence[Marker], t_w_c: Mat, t_c_w: Mat
                      ) -> tuple[npt.NDArray[np.bool_], Mat]:
        """:meth:`visible` for every marker of ``scene`` at once (each occluded by the
        occluders and the other markers' sheets), and every marker's ``T_C_K`` (n x 4 x 4).

        Why batched: the camera runs every frame of every simulated flight, and the per-marker
        loop of small numpy calls (five sight lines times every other sheet) cost about 1 ms a
        frame, more than the 1 kHz physics between two frames. The arithmetic is the per-marker
        test's, in arrays: dot products go through ``matmul`` on (1 x 3) @ (3 x 1) stacks,
        which is the dot the 1-D ``@`` computes, and matrix products on stacks are the 2-D
        products per matrix, so the decisions are the per-marker test's (tests/test_camera.py
        checks decisions and detections bit for bit against it on random scenes)."""
        cfg = self.noise
        focal, centre, image_max = self._pixel_arrays()
        n = len(scene)
        if n == 0:
            return np.zeros(0, dtype=bool), np.zeros((0, 4, 4))
        poses = np.array([m.pose for m in scene])  # T_W_K, (n, 4, 4)
        t_c_k = t_c_w @ poses
        trans = t_c_k[:, :3, 3]
        distance = np.sqrt(_dot(trans, trans))
        corners_k = np.array([m.corners_k for m in scene])  # (n, 4, 3)
        corners_c = corners_k @ np.swapaxes(t_c_k[:, :3, :3], 1, 2) + trans[:, None, :]
        ok = ((cfg.min_range_m <= distance) & (distance <= cfg.max_range_m)
              & np.all(corners_c[:, :, 2] > 1e-6, axis=1))  # not behind (or in) its plane
        live = np.flatnonzero(ok)
        if live.size == 0:
            return ok, t_c_k
        # The rest only for those still in: every corner is in front, so no division by 0.
        # u and v together: (f * x / z + c) per axis, the projection of PinholeIntrinsics.
        cc = corners_c[live]
        uv = focal * cc[:, :, :2] / cc[:, :, 2:] + centre
        edge = uv - uv[:, [3, 0, 1, 2], :]  # each corner from the one before it
        to_camera = -trans[live] / distance[live, None]
        ok[live] = (np.all((uv >= -0.5) & (uv <= image_max), axis=(1, 2))
                    & (np.min(np.sqrt(edge[:, :, 0] * edge[:, :, 0]
                                      + edge[:, :, 1] * edge[:, :, 1]), axis=1)
                       >= cfg.min_side_px)
                    & (_dot(t_c_k[live, :3, 2], to_camera)
                       >= math.cos(cfg.max_view_angle_rad)))  # not too oblique, not behind
        live = np.flatnonzero(ok)
        if live.size == 0:
            return ok, t_c_k
        # Occlusion: the sight lines from the eye to each candidate's centre and corners
        # against every occluder and every other marker's sheet (a sheet's pose is its
        # marker's).
        eye = t_w_c[:3, 3]
        occluder_poses, occluder_half = self._occluder_arrays()
        rect_poses = np.concatenate([occluder_poses, poses])  # (b, 4, 4)
        half = np.concatenate([occluder_half, [m.paper_half_m for m in scene]])  # (b, 2)
        normals = rect_poses[:, :3, 2]
        centres = rect_poses[:, :3, 3]
        targets = np.array([scene[i].sight_targets_w for i in live.tolist()])  # (c, 5, 3)
        direction = (targets - eye)[:, :, None, :]  # (c, 5, 1, 3)
        reach = np.sqrt(_dot(direction, direction))  # (c, 5, 1)
        denom = _dot(direction, normals)  # (c, 5, b)
        # s: where along the sight line it crosses each plane; -1 (no crossing) when parallel
        s = np.divide(_dot(centres - eye, normals), denom, out=np.full(denom.shape, -1.0),
                      where=np.abs(denom) >= 1e-12)
        point = eye + s[..., None] * direction - centres  # the crossing, from the centre
        local = (point[..., None, :] @ rect_poses[:, :3, :2])[..., 0, :]  # in-plane x, y
        blocked = ((s > 0.0) & (s < 1.0) & np.all(np.abs(local) <= half, axis=-1)
                   & (s * reach < reach - _DEPTH_TIE_M))
        own_sheet = len(self.occluders) + live  # a marker's own sheet does not hide it
        blocked[np.arange(live.size), :, own_sheet] = False
        ok[live[blocked.any(axis=(1, 2))]] = False
        return ok, t_c_k

    def _pixel_arrays(self) -> tuple[Mat, Mat, Mat]:
        """(fx, fy), (cx, cy) and the last pixel centres (w - 0.5, h - 0.5) of
        :attr:`intrinsics`, made once (and again if it is replaced)."""
        intr = self.intrinsics
        cached = self._pixel_cache
        if cached is None or cached[0] is not intr:
            cached = (intr, np.array([intr.fx_px, intr.fy_px]), np.array([intr.cx_px, intr.cy_px]),
                      np.array([intr.width_px - 0.5, intr.height_px - 0.5]))
            self._pixel_cache = cached
        return cached[1], cached[2], cached[3]

    def _occluder_arrays(self) -> tuple[Mat, Mat]:
        """The fixed occluders' poses (k x 4 x 4) and half (width, height) (k x 2), made once
        (and again if :attr:`occluders` is replaced)."""
        rects = self.occluders
        cached = self._occluder_cache
        if cached is None or cached[0] is not rects:
            cached = (rects, np.array([r.pose for r in rects]).reshape(-1, 4, 4),
                      np.array([(r.width_m / 2.0, r.height_m / 2.0) for r in rects]
                               ).reshape(-1, 2))
            self._occluder_cache = cached
        return cached[1], cached[2]

    def detect(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> list[MarkerDetection]:
        t_us = _time_us(t_s)
        scene = _check_markers(markers)
        t_w_c = _rigid("camera_pose", camera_pose)
        t_c_w = _invert(t_w_c)
        cfg = self.noise
        seen, t_c_k = self._visible_mask(scene, t_w_c, t_c_w)
        kept: list[int] = []
        rotation_draws: list[Vec] = []
        position_draws: list[Vec] = []
        for i in sorted(np.flatnonzero(seen).tolist(), key=lambda j: scene[j].marker_id):
            # Each marker's noise comes from its own (seed, t, id) stream, so not drawing it
            # for a marker out of sight changes no other marker's detection.
            rng = _stream(self.seed, t_us, scene[i].marker_id)
            drop_draw, position_draw, rotation_draw = (
                rng.random(), rng.standard_normal(3), rng.standard_normal(3))
            if drop_draw < cfg.dropout_probability:
                continue
            kept.append(i)
            rotation_draws.append(rotation_draw)
            position_draws.append(position_draw)
        if not kept:
            return []
        # The noisy poses of all the kept markers as stacks (each product the same as for one
        # marker alone: matmul on a stack runs the 2-D product per matrix).
        t_c_k = t_c_k[kept]
        rotation = _rotations_from_vectors(cfg.orientation_noise_rad
                                           * np.array(rotation_draws)) @ t_c_k[:, :3, :3]
        translation = t_c_k[:, :3, 3] + cfg.position_noise_m * np.array(position_draws)
        corners_c = (np.array([scene[i].corners_k for i in kept]) @ np.swapaxes(rotation, 1, 2)
                     + translation[:, None, :])
        intr = self.intrinsics
        corners = np.stack([intr.fx_px * corners_c[:, :, 0] / corners_c[:, :, 2] + intr.cx_px,
                            intr.fy_px * corners_c[:, :, 1] / corners_c[:, :, 2] + intr.cy_px],
                           axis=2)
        t = float(t_s)
        return [MarkerDetection(scene[i].marker_id, rotation[j], translation[j], corners[j], t)
                for j, i in enumerate(kept)]


# ----------------------------------------------------------------------------- rendered mode

class RenderedCamera(Camera):
    """Detections from an image: :meth:`render` draws the scene in greyscale (background
    ``background_grey``, occluders ``occluder_grey``, markers as printed ``cv2.aruco``
    DICT_4X4_50 markers with a white quiet zone, z-buffered, Gaussian pixel noise of
    ``pixel_noise_grey``), :meth:`detect_image` runs ``cv2.aruco.ArucoDetector`` (sub-pixel
    corner refinement) and ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)`` with the true side
    lengths. Only ids 0-49 can be drawn. Rectangles that reach behind the near plane
    (``near_m``) are not drawn."""

    def __init__(self, intrinsics: PinholeIntrinsics, *, seed: int = 0,
                 occluders: Sequence[Rectangle] = (), pixel_noise_grey: float = 2.0,
                 background_grey: int = 110, occluder_grey: int = 70, near_m: float = 0.01
                 ) -> None:
        super().__init__(intrinsics, seed=seed, occluders=occluders)
        self.pixel_noise_grey = _non_negative("pixel_noise_grey", pixel_noise_grey)
        for name, value in (("background_grey", background_grey),
                            ("occluder_grey", occluder_grey)):
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
                raise ValueError(f"{name} must be an integer in 0..255, got {value!r}")
        self.background_grey = background_grey
        self.occluder_grey = occluder_grey
        self.near_m = _positive("near_m", near_m)
        import cv2  # lazily: only the rendered camera needs OpenCV

        self._cv2 = cv2
        self._dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(self._dictionary, parameters)
        self._textures: dict[tuple[int, int], npt.NDArray[np.float32]] = {}
        # flat textures are large so that only their outer half texel blends with what is behind
        self._flat_occluder = np.full((256, 256), float(occluder_grey), dtype=np.float32)
        self._flat_white = np.full((256, 256), 255.0, dtype=np.float32)
        self._ones_cache: dict[tuple[int, ...], npt.NDArray[np.float32]] = {}

    # -- drawing

    def _texture(self, marker_id: int, px_per_bit: int) -> npt.NDArray[np.float32]:
        key = (marker_id, px_per_bit)
        if key not in self._textures:
            image = self._cv2.aruco.generateImageMarker(
                self._dictionary, marker_id, _MARKER_BITS * px_per_bit, borderBits=1)
            margin = MARKER_MARGIN_BITS * px_per_bit
            padded = np.pad(image, margin, constant_values=255)
            self._textures[key] = padded.astype(np.float32)
        return self._textures[key]

    def _draw(self, canvas: npt.NDArray[np.float32], zbuffer: npt.NDArray[np.float32],
              texture: npt.NDArray[np.float32], t_c_r: Mat, width_m: float, height_m: float,
              depth_bias_m: float, region: tuple[int, int, int, int]) -> None:
        """Warp ``texture`` (spanning the rectangle of ``t_c_r``) into the z-buffered canvas,
        which covers the image ``region`` (u0, v0, u1, v1; pixels u0 <= u < u1, ...)."""
        cv2 = self._cv2
        intr = self.intrinsics
        hw, hh = width_m / 2.0, height_m / 2.0
        local = np.array([[-hw, hh, 0.0], [hw, hh, 0.0], [hw, -hh, 0.0], [-hw, -hh, 0.0]])
        corners_c = local @ t_c_r[:3, :3].T + t_c_r[:3, 3]
        if np.any(corners_c[:, 2] <= self.near_m):
            return
        pixels = intr.project(corners_c)
        ru0, rv0, ru1, rv1 = region
        u0 = max(int(math.floor(pixels[:, 0].min())) - 1, ru0)
        v0 = max(int(math.floor(pixels[:, 1].min())) - 1, rv0)
        u1 = min(int(math.ceil(pixels[:, 0].max())) + 2, ru1)
        v1 = min(int(math.ceil(pixels[:, 1].max())) + 2, rv1)
        if u1 <= u0 or v1 <= v0:
            return
        rows, cols = texture.shape
        source = np.array([[-0.5, -0.5], [cols - 0.5, -0.5], [cols - 0.5, rows - 0.5],
                           [-0.5, rows - 0.5]], dtype=np.float32)
        target = (pixels - [u0, v0]).astype(np.float32)
        homography = cv2.getPerspectiveTransform(source, target)
        size = (u1 - u0, v1 - v0)
        colour = cv2.warpPerspective(texture, homography, size, flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
        alpha = cv2.warpPerspective(self._ones(texture.shape), homography, size,
                                    flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                    borderValue=0.0)
        # depth along the optical axis of each pixel's ray on the rectangle's plane (float32:
        # the tie margin of 1 mm is far above its resolution at a few metres)
        normal = t_c_r[:3, 2]
        offset = float(normal @ t_c_r[:3, 3])
        u = ((np.arange(u0, u1) - intr.cx_px) * (normal[0] / intr.fx_px)).astype(np.float32)
        v = ((np.arange(v0, v1) - intr.cy_px) * (normal[1] / intr.fy_px)
             + normal[2]).astype(np.float32)
        denom = u[None, :] + v[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = np.float32(offset) / denom
        depth -= np.float32(depth_bias_m)
        rows_in = slice(v0 - rv0, v1 - rv0)
        cols_in = slice(u0 - ru0, u1 - ru0)
        zone = zbuffer[rows_in, cols_in]
        mask = depth < zone
        mask &= depth > 0.0
        alpha *= mask
        patch = canvas[rows_in, cols_in]
        colour -= patch
        colour *= alpha
        patch += colour
        mask &= alpha >= 0.5
        np.copyto(zone, depth, where=mask)

    def _ones(self, shape: tuple[int, ...]) -> npt.NDArray[np.float32]:
        """A texture-sized plane of ones (the coverage the alpha warp samples), made once."""
        ones = self._ones_cache.get(shape)
        if ones is None:
            ones = self._ones_cache[shape] = np.ones(shape, dtype=np.float32)
        return ones

    def _scene(self, markers: Sequence[Marker], camera_pose: Any) -> tuple[list[Marker], Mat]:
        scene = _check_markers(markers)
        for m in scene:
            if m.marker_id >= _DICTIONARY_SIZE:
                raise ValueError(f"the rendered camera draws {ARUCO_DICTIONARY} ids 0-"
                                 f"{_DICTIONARY_SIZE - 1}, got marker id {m.marker_id}")
        return scene, _invert(_rigid("camera_pose", camera_pose))

    def _render(self, t_us: int, scene: Sequence[Marker], t_c_w: Mat,
                region: tuple[int, int, int, int]) -> npt.NDArray[np.uint8]:
        """The part ``region`` (u0, v0, u1, v1) of the frame: every rectangle drawn where it
        falls inside, the per-frame noise drawn for the region's pixels."""
        intr = self.intrinsics
        u0, v0, u1, v1 = region
        canvas = np.full((v1 - v0, u1 - u0), float(self.background_grey), dtype=np.float32)
        zbuffer = np.full(canvas.shape, np.inf, dtype=np.float32)
        flat = self._flat_occluder
        for rect in self.occluders:
            t_c_r = t_c_w @ rect.pose
            self._draw(canvas, zbuffer, flat, t_c_r, rect.width_m, rect.height_m, 0.0, region)
        white = self._flat_white
        for marker in scene:
            t_c_k = t_c_w @ marker.pose
            paper = marker.paper
            depth = max(float(t_c_k[2, 3]), self.near_m)
            side_px = intr.fx_px * marker.side_m / depth
            px_per_bit = int(min(max(math.ceil(side_px / _MARKER_BITS), 2), 64))
            facing = float(t_c_k[:3, 2] @ t_c_k[:3, 3]) < 0.0  # the face points at the eye
            texture = self._texture(marker.marker_id, px_per_bit) if facing else white
            self._draw(canvas, zbuffer, texture, t_c_k, paper.width_m, paper.height_m,
                       _DEPTH_TIE_M, region)
        if self.pixel_noise_grey > 0.0:
            # cv2's (thread-local) generator, seeded per frame: 5x faster than numpy's normal
            noise = np.empty_like(canvas)
            seed = int(np.random.SeedSequence([self.seed, t_us]).generate_state(1)[0]) & 0x7FFFFFFF
            self._cv2.setRNGSeed(seed)
            self._cv2.randn(noise, np.zeros(1), np.array([self.pixel_noise_grey]))
            canvas += noise
        return np.clip(np.rint(canvas), 0, 255).astype(np.uint8)

    def render(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> npt.NDArray[np.uint8]:
        """The greyscale frame (height x width, uint8) the camera sees at ``t_s``."""
        t_us = _time_us(t_s)
        scene, t_c_w = self._scene(markers, camera_pose)
        intr = self.intrinsics
        return self._render(t_us, scene, t_c_w, (0, 0, intr.width_px, intr.height_px))

    def _marker_region(self, scene: Sequence[Marker], t_c_w: Mat
                       ) -> tuple[int, int, int, int] | None:
        """The image box (u0, v0, u1, v1) around every marker face that could be decoded (in
        front of the near plane, its printed face towards the camera, partly in the image),
        widened by :data:`_DETECT_MARGIN_PX` and cut to the image; None if there is none."""
        intr = self.intrinsics
        box: list[float] | None = None
        for marker in scene:
            t_c_k = t_c_w @ marker.pose
            if float(t_c_k[:3, 2] @ t_c_k[:3, 3]) >= 0.0:
                continue  # its back (a white sheet) faces the camera
            hw, hh = marker.paper_half_m
            local = np.array([[-hw, hh, 0.0], [hw, hh, 0.0], [hw, -hh, 0.0], [-hw, -hh, 0.0]])
            corners_c = local @ t_c_k[:3, :3].T + t_c_k[:3, 3]
            if np.any(corners_c[:, 2] <= self.near_m):
                continue  # not drawn (see _draw)
            pixels = intr.project(corners_c)
            lo, hi = pixels.min(axis=0), pixels.max(axis=0)
            if hi[0] < 0.0 or hi[1] < 0.0 or lo[0] > intr.width_px or lo[1] > intr.height_px:
                continue  # wholly outside the image
            if box is None:
                box = [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]
            else:
                box = [min(box[0], lo[0]), min(box[1], lo[1]), max(box[2], hi[0]),
                       max(box[3], hi[1])]
        if box is None:
            return None
        m = _DETECT_MARGIN_PX
        u0 = max(int(math.floor(box[0])) - m, 0)
        v0 = max(int(math.floor(box[1])) - m, 0)
        u1 = min(int(math.ceil(box[2])) + m + 1, intr.width_px)
        v1 = min(int(math.ceil(box[3])) + m + 1, intr.height_px)
        if u1 - u0 < 2 or v1 - v0 < 2:
            return None
        return u0, v0, u1, v1

    # -- detecting

    def detect_image(self, image: Any, markers: Sequence[Marker], t_s: float = 0.0
                     ) -> list[MarkerDetection]:
        """ArUco detection and IPPE_SQUARE pose of the scene's markers found in ``image``
        (ids not in ``markers`` are ignored: their side length is unknown)."""
        return self._detect_in(np.asarray(image), _check_markers(markers), t_s, (0, 0))

    def _detect_in(self, image: npt.NDArray[np.uint8], scene: Sequence[Marker], t_s: float,
                   origin: tuple[int, int]) -> list[MarkerDetection]:
        """:meth:`detect_image` on a crop of the frame whose top-left pixel is ``origin``
        (u, v) of the frame (the corners are reported in frame pixels)."""
        cv2 = self._cv2
        sides = {m.marker_id: m.side_m for m in scene}
        corners_list, ids, _rejected = self._detector.detectMarkers(image)
        if ids is None:
            return []
        camera_matrix = self.intrinsics.matrix
        distortion = np.zeros(5)
        shift = np.array(origin, dtype=np.float64)
        out: list[MarkerDetection] = []
        for corners, marker_id in zip(corners_list, ids.ravel().tolist(), strict=True):
            if marker_id not in sides:
                continue
            image_points = np.asarray(corners, dtype=np.float64).reshape(4, 2) + shift
            object_points = marker_corners_in_marker_frame(sides[marker_id])
            ok, rvec, tvec = cv2.solvePnP(object_points, image_points, camera_matrix,
                                          distortion, flags=cv2.SOLVEPNP_IPPE_SQUARE)
            if not ok:
                continue
            rotation, _ = cv2.Rodrigues(rvec)
            out.append(MarkerDetection(int(marker_id), np.asarray(rotation, dtype=np.float64),
                                       np.asarray(tvec, dtype=np.float64).reshape(3),
                                       image_points, float(t_s)))
        out.sort(key=lambda d: d.marker_id)
        return out

    def detect(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> list[MarkerDetection]:
        """:meth:`detect_image` of the frame at ``t_s``, drawn and searched only in the box
        around the markers that could be decoded (:meth:`_marker_region`): the rest of the
        frame is background and occluders, where no marker can be found, and drawing, noising
        and thresholding a full 640 x 480 frame cost several times more than the markers'
        part. The margin keeps the detector's adaptive-threshold windows (up to 23 px) and the
        corner refinement inside the crop, so what it sees around a marker is the full frame's
        (the crop's pixel noise is its own draw, seeded by (seed, t) as the frame's)."""
        t_us = _time_us(t_s)
        scene, t_c_w = self._scene(markers, camera_pose)
        region = self._marker_region(scene, t_c_w)
        if region is None:
            return []
        image = self._render(t_us, scene, t_c_w, region)
        return self._detect_in(image, scene, t_s, (region[0], region[1]))
