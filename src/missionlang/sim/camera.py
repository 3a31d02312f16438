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


def _time_us(t_s: float) -> int:
    if isinstance(t_s, bool) or not math.isfinite(t_s) or t_s < 0.0:
        raise ValueError(f"t_s must be a finite time >= 0, got {t_s!r}")
    return int(round(t_s * 1e6))


def look_at(eye_m: Any, target_m: Any, up: Any = (0.0, 0.0, 1.0)) -> Mat:
    """``T_W_C`` of a camera at ``eye_m`` whose optical axis (C's z) points at ``target_m``,
    image x to the right and image y down with respect to the world direction ``up``."""
    eye = _matrix("eye_m", eye_m, (3,))
    z = _matrix("target_m", target_m, (3,)) - eye
    if np.linalg.norm(z) < 1e-12:
        raise ValueError("target_m must differ from eye_m")
    z /= np.linalg.norm(z)
    x = np.cross(z, _matrix("up", up, (3,)))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("up must not be parallel to the viewing direction")
    x /= np.linalg.norm(x)
    t = np.eye(4)
    t[:3, :3] = np.column_stack([x, np.cross(z, x), z])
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

    @property
    def paper(self) -> Rectangle:
        """The printed sheet: the black square and its white quiet zone."""
        paper_m = self.side_m * (_MARKER_BITS + 2 * MARKER_MARGIN_BITS) / _MARKER_BITS
        return Rectangle(self.pose, paper_m, paper_m)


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


def _segment_hits_rectangle(start_m: Vec, end_m: Vec, rect: Rectangle) -> float | None:
    """The distance from ``start_m`` at which the segment crosses ``rect``, or None."""
    normal = rect.pose[:3, 2]
    direction = end_m - start_m
    denom = float(normal @ direction)
    if abs(denom) < 1e-12:
        return None
    s = float(normal @ (rect.pose[:3, 3] - start_m)) / denom
    if not 0.0 < s < 1.0:
        return None
    local = rect.pose[:3, :3].T @ (start_m + s * direction - rect.pose[:3, 3])
    if abs(local[0]) > rect.width_m / 2.0 or abs(local[1]) > rect.height_m / 2.0:
        return None
    return s * float(np.linalg.norm(direction))


def _rotation_from_vector(rotvec: Vec) -> Mat:
    """Rodrigues' formula: the rotation of a rotation vector (axis * angle)."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-15:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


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

    def visible(self, marker: Marker, markers: Sequence[Marker], camera_pose: Mat) -> bool:
        """The noise-free visibility test (field of view, range, angle, size, occlusion)."""
        cfg = self.noise
        t_c_w = _invert(camera_pose)
        t_c_k = t_c_w @ marker.pose
        distance = float(np.linalg.norm(t_c_k[:3, 3]))
        if not cfg.min_range_m <= distance <= cfg.max_range_m:
            return False
        corners_c = marker_corners_in_marker_frame(marker.side_m) @ t_c_k[:3, :3].T \
            + t_c_k[:3, 3]
        if np.any(corners_c[:, 2] <= 1e-6):
            return False  # behind (or in the plane of) the camera
        pixels = self.intrinsics.project(corners_c)
        if not self.intrinsics.in_image(pixels):
            return False
        if np.min(np.linalg.norm(pixels - np.roll(pixels, 1, axis=0), axis=1)) < cfg.min_side_px:
            return False
        to_camera = -t_c_k[:3, 3] / distance
        if float(t_c_k[:3, 2] @ to_camera) < math.cos(cfg.max_view_angle_rad):
            return False  # seen too obliquely, or from behind
        eye = camera_pose[:3, 3]
        targets = np.vstack([marker.pose[:3, 3],
                             marker_corners_in_marker_frame(marker.side_m)
                             @ marker.pose[:3, :3].T + marker.pose[:3, 3]])
        blockers = list(self.occluders) + [m.paper for m in markers if m is not marker]
        for target in targets:
            reach = float(np.linalg.norm(target - eye))
            for rect in blockers:
                hit = _segment_hits_rectangle(eye, target, rect)
                if hit is not None and hit < reach - _DEPTH_TIE_M:
                    return False
        return True

    def detect(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> list[MarkerDetection]:
        t_us = _time_us(t_s)
        scene = _check_markers(markers)
        t_w_c = _rigid("camera_pose", camera_pose)
        t_c_w = _invert(t_w_c)
        cfg = self.noise
        out: list[MarkerDetection] = []
        for marker in sorted(scene, key=lambda m: m.marker_id):
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, t_us,
                                                                marker.marker_id]))
            drop_draw, position_draw, rotation_draw = (
                rng.random(), rng.standard_normal(3), rng.standard_normal(3))
            if not self.visible(marker, scene, t_w_c) or drop_draw < cfg.dropout_probability:
                continue
            t_c_k = t_c_w @ marker.pose
            rotation = _rotation_from_vector(cfg.orientation_noise_rad * rotation_draw) \
                @ t_c_k[:3, :3]
            translation = t_c_k[:3, 3] + cfg.position_noise_m * position_draw
            corners = self.intrinsics.project(
                marker_corners_in_marker_frame(marker.side_m) @ rotation.T + translation)
            out.append(MarkerDetection(marker.marker_id, rotation, translation, corners,
                                       float(t_s)))
        return out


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
              depth_bias_m: float) -> None:
        """Warp ``texture`` (spanning the rectangle of ``t_c_r``) into the z-buffered canvas."""
        cv2 = self._cv2
        intr = self.intrinsics
        hw, hh = width_m / 2.0, height_m / 2.0
        local = np.array([[-hw, hh, 0.0], [hw, hh, 0.0], [hw, -hh, 0.0], [-hw, -hh, 0.0]])
        corners_c = local @ t_c_r[:3, :3].T + t_c_r[:3, 3]
        if np.any(corners_c[:, 2] <= self.near_m):
            return
        pixels = intr.project(corners_c)
        u0 = max(int(math.floor(pixels[:, 0].min())) - 1, 0)
        v0 = max(int(math.floor(pixels[:, 1].min())) - 1, 0)
        u1 = min(int(math.ceil(pixels[:, 0].max())) + 2, intr.width_px)
        v1 = min(int(math.ceil(pixels[:, 1].max())) + 2, intr.height_px)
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
        alpha = cv2.warpPerspective(np.ones_like(texture), homography, size,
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
        zone = zbuffer[v0:v1, u0:u1]
        mask = depth < zone
        mask &= depth > 0.0
        alpha *= mask
        patch = canvas[v0:v1, u0:u1]
        colour -= patch
        colour *= alpha
        patch += colour
        mask &= alpha >= 0.5
        np.copyto(zone, depth, where=mask)

    def render(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> npt.NDArray[np.uint8]:
        """The greyscale frame (height x width, uint8) the camera sees at ``t_s``."""
        t_us = _time_us(t_s)
        scene = _check_markers(markers)
        for m in scene:
            if m.marker_id >= _DICTIONARY_SIZE:
                raise ValueError(f"the rendered camera draws {ARUCO_DICTIONARY} ids 0-"
                                 f"{_DICTIONARY_SIZE - 1}, got marker id {m.marker_id}")
        t_c_w = _invert(_rigid("camera_pose", camera_pose))
        intr = self.intrinsics
        canvas = np.full((intr.height_px, intr.width_px), float(self.background_grey),
                         dtype=np.float32)
        zbuffer = np.full(canvas.shape, np.inf, dtype=np.float32)
        flat = self._flat_occluder
        for rect in self.occluders:
            t_c_r = t_c_w @ rect.pose
            self._draw(canvas, zbuffer, flat, t_c_r, rect.width_m, rect.height_m, 0.0)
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
                       _DEPTH_TIE_M)
        if self.pixel_noise_grey > 0.0:
            # cv2's (thread-local) generator, seeded per frame: 5x faster than numpy's normal
            noise = np.empty_like(canvas)
            seed = int(np.random.SeedSequence([self.seed, t_us]).generate_state(1)[0]) & 0x7FFFFFFF
            self._cv2.setRNGSeed(seed)
            self._cv2.randn(noise, np.zeros(1), np.array([self.pixel_noise_grey]))
            canvas += noise
        return np.clip(np.rint(canvas), 0, 255).astype(np.uint8)

    # -- detecting

    def detect_image(self, image: Any, markers: Sequence[Marker], t_s: float = 0.0
                     ) -> list[MarkerDetection]:
        """ArUco detection and IPPE_SQUARE pose of the scene's markers found in ``image``
        (ids not in ``markers`` are ignored: their side length is unknown)."""
        cv2 = self._cv2
        sides = {m.marker_id: m.side_m for m in _check_markers(markers)}
        corners_list, ids, _rejected = self._detector.detectMarkers(np.asarray(image))
        if ids is None:
            return []
        camera_matrix = self.intrinsics.matrix
        distortion = np.zeros(5)
        out: list[MarkerDetection] = []
        for corners, marker_id in zip(corners_list, ids.ravel().tolist(), strict=True):
            if marker_id not in sides:
                continue
            image_points = np.asarray(corners, dtype=np.float64).reshape(4, 2)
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
        return self.detect_image(self.render(t_s, markers, camera_pose), markers, t_s)
