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
import operator
import threading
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

def _matrix(name: str, value: Any, shape: tuple[int, ...], finite: bool = True) -> Mat:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers of shape {shape}") from None
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {array.shape}")
    if finite and not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def _rigid_rows(name: str, value: Any) -> tuple[Mat, list[list[float]]]:
    """:func:`_rigid` and the matrix as Python rows. Called for every pose the camera sees,
    every frame: the checks run on the 16 Python floats of one ``tolist`` (finite, RᵀR = I
    within 1e-6, det R >= 0, last row 0 0 0 1 within 1e-8), where numpy reductions on a
    4 x 4 cost ten times more."""
    t = _matrix(name, value, (4, 4), finite=False)
    rows = t.tolist()
    (r00, r01, r02, x), (r10, r11, r12, y), (r20, r21, r22, z), (a, b, c, d) = rows
    if not math.isfinite(r00 + r01 + r02 + x + r10 + r11 + r12 + y + r20 + r21 + r22 + z
                         + a + b + c + d) and not np.all(np.isfinite(t)):
        raise ValueError(f"{name} must be finite")  # (a finite sum can overflow: numpy says)
    det = (r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20)
           + r02 * (r10 * r21 - r11 * r20))
    if not (abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0) <= 1e-6
            and abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0) <= 1e-6
            and abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0) <= 1e-6
            and abs(r00 * r01 + r10 * r11 + r20 * r21) <= 1e-6
            and abs(r00 * r02 + r10 * r12 + r20 * r22) <= 1e-6
            and abs(r01 * r02 + r11 * r12 + r21 * r22) <= 1e-6
            and det >= 0.0 and abs(a) <= 1e-8 and abs(b) <= 1e-8 and abs(c) <= 1e-8
            and abs(d - 1.0) <= 1e-8):
        raise ValueError(f"{name} must be a rigid transform (rotation and translation)")
    return t, rows


def _rigid(name: str, value: Any) -> Mat:
    """``value`` as a float 4 x 4 copy, checked to be a rigid transform (ValueError if not)."""
    return _rigid_rows(name, value)[0]


def _dot_matmul(a: Mat, b: Mat) -> Mat:
    """Dot products along the last axis, broadcast over the others, as ``matmul`` of
    (1 x 3) @ (3 x 1) stacks: the same dot (summation order and rounding) as ``a @ b`` on two
    1-D vectors, so batched tests round like the per-vector ones."""
    return (a[..., None, :] @ b[..., :, None])[..., 0, 0]


if hasattr(np, "vecdot"):  # numpy >= 2.0
    def _dot(a: Mat, b: Mat) -> Mat:
        """:func:`_dot_matmul` in one call: vecdot's loop runs the dot that matmul runs for a
        row times a column (tests/test_camera.py checks that they agree bit for bit)."""
        return np.vecdot(a, b)  # type: ignore[no-any-return]
else:  # pragma: no cover
    _dot = _dot_matmul


def _inverse_translation(t: Mat) -> list[float]:
    # -Rᵀ p exactly as first written (the negated transposed view times p: one BLAS gemv),
    # so every inverse, and all that is computed from it, rounds as it always did.
    return (-t[:3, :3].T @ t[:3, 3]).tolist()


def _invert(t: Mat) -> Mat:
    """The inverse of the rigid transform ``t`` (Rᵀ and -Rᵀ p)."""
    (r00, r01, r02, _), (r10, r11, r12, _), (r20, r21, r22, _), _ = t.tolist()
    x, y, z = _inverse_translation(t)
    return np.array([[r00, r10, r20, x], [r01, r11, r21, y], [r02, r12, r22, z],
                     [0.0, 0.0, 0.0, 1.0]])


def _rigid_and_inverse(name: str, value: Any) -> tuple[Mat, Mat]:
    """``(_rigid(name, value), _invert(...))`` with one ``tolist``."""
    t, ((r00, r01, r02, _), (r10, r11, r12, _), (r20, r21, r22, _), _) = _rigid_rows(name, value)
    x, y, z = _inverse_translation(t)
    return t, np.array([[r00, r10, r20, x], [r01, r11, r21, y], [r02, r12, r22, z],
                        [0.0, 0.0, 0.0, 1.0]])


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
    faster: a uint32 array is one word per entry, as each int below 2³² is in a list, and
    skips the list's per-item conversion. (:class:`_NoiseStreams` is the analytic camera's
    faster way to the same streams.)"""
    if max(words) < 2**32 and min(words) >= 0:
        return np.random.default_rng(np.array(words, dtype=np.uint32))
    return np.random.default_rng(np.random.SeedSequence(list(words)))


# numpy's SeedSequence (numpy/random/bit_generator.pyx, unchanged since numpy 1.17: its
# streams are part of numpy's stream-compatibility promise) and PCG64 seeding (pcg64.c).
_M32 = 0xFFFFFFFF
_M128 = (1 << 128) - 1
_PCG64_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341


def _hash_constants(init: int, multiplier: int, count: int) -> tuple[tuple[int, int], ...]:
    """The (xor, multiplier) pair of each successive ``hashmix`` call: SeedSequence's hash
    constant is stepped by a fixed multiplier at every call, whatever is hashed."""
    out = []
    h = init
    for _ in range(count):
        following = (h * multiplier) & _M32
        out.append((h, following))
        h = following
    return tuple(out)


# mix_entropy's 16 calls (a pool of 4 words, at most 4 words of entropy) and generate_state's
# 8: _NoiseStreams and _frame_pool have them as literals; mix() is (0xCA01F9DD x - 0x4973F715 y)
# mod 2³² and r ^ r >> 16.
_HA = _hash_constants(0x43B0D7E5, 0x931E8875, 16)
_HB = _hash_constants(0x8B51F9DD, 0x58F38DED, 8)


class _NoiseStreams:
    """The generator of ``SeedSequence([seed, t_us, marker_id])`` (the stream :func:`_stream`
    makes, the same numbers), three times faster: numpy's seeding (SeedSequence's 32-bit hash
    of the words into a pool of four, ``generate_state(4, uint64)``, PCG64's ``srandom``) on
    Python ints, its part that depends only on (seed, t_us) done once per frame, and the state
    set into one reused generator instead of a new one per marker. The returned generator is
    this object's: its state is replaced at the next call, so draw from it before then. Each
    call sets the whole state (position, increment, no buffered 32-bit half), so the numbers
    drawn are a function of the three words alone, whatever was called before."""

    def __init__(self) -> None:
        # Only the thread that made it uses the reused generator and the caches; any other
        # gets a generator of its own from _stream (the same numbers, at numpy's cost).
        self._thread = threading.get_ident()
        self._bitgen = np.random.PCG64(0)
        self._generator = np.random.Generator(self._bitgen)
        self._frame: tuple[int, ...] = ()  # (seed, t_us, m0, m1, m3, h5, h8) of the last frame
        self._ids: dict[int, int] = {}  # id -> pool word 2 after step 5, for the frame's seed

    def __call__(self, seed: int, t_us: int, marker_id: int) -> np.random.Generator:
        if not (0 <= seed <= _M32 and 0 <= t_us <= _M32 and 0 <= marker_id <= _M32) \
                or threading.get_ident() != self._thread:
            return _stream(seed, t_us, marker_id)  # (words above 2³² become several words)
        # (the constants are _HA's and _HB's, as literals: tests/test_camera.py checks the
        # states against numpy's)
        frame = self._frame
        if not frame or frame[1] != t_us or frame[0] != seed:
            if not frame or frame[0] != seed:
                self._ids.clear()
            frame = self._frame = _frame_pool(seed, t_us)
        _, _, m0, m1, m3, h5, h8 = frame
        m2 = self._ids.get(marker_id)
        if m2 is None:
            v = ((marker_id ^ 0x8488043D) * 0x5A9057E1) & 0xFFFFFFFF
            # step 5: with word 0's hash
            m2 = (0xCA01F9DD * (v ^ (v >> 16)) - 0x4973F715 * h5) & 0xFFFFFFFF
            m2 ^= m2 >> 16
            if len(self._ids) > 4096:
                self._ids.clear()
            self._ids[marker_id] = m2
        m2 = (0xCA01F9DD * m2 - 0x4973F715 * h8) & 0xFFFFFFFF  # step 8: with word 1's hash
        m2 ^= m2 >> 16
        # steps 10-15: word 2 into 0, 1, 3, then word 3 into 0, 1, 2
        v = ((m2 ^ 0xCC132E1D) * 0x83A97B41) & 0xFFFFFFFF
        m0 = (0xCA01F9DD * m0 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m0 ^= m0 >> 16
        v = ((m2 ^ 0x83A97B41) * 0xFA8DDCB5) & 0xFFFFFFFF
        m1 = (0xCA01F9DD * m1 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m1 ^= m1 >> 16
        v = ((m2 ^ 0xFA8DDCB5) * 0xAC4C06B9) & 0xFFFFFFFF
        m3 = (0xCA01F9DD * m3 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m3 ^= m3 >> 16
        v = ((m3 ^ 0xAC4C06B9) * 0x26FF5A8D) & 0xFFFFFFFF
        m0 = (0xCA01F9DD * m0 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m0 ^= m0 >> 16
        v = ((m3 ^ 0x26FF5A8D) * 0x0E554A71) & 0xFFFFFFFF
        m1 = (0xCA01F9DD * m1 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m1 ^= m1 >> 16
        v = ((m3 ^ 0x0E554A71) * 0x78C50DA5) & 0xFFFFFFFF
        m2 = (0xCA01F9DD * m2 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
        m2 ^= m2 >> 16
        # generate_state(4, uint64): 8 words from the pool in turn, paired little-endian
        v = ((m0 ^ 0x8B51F9DD) * 0x464A0A99) & 0xFFFFFFFF
        w0 = v ^ (v >> 16)
        v = ((m1 ^ 0x464A0A99) * 0x819D14A5) & 0xFFFFFFFF
        w1 = v ^ (v >> 16)
        v = ((m2 ^ 0x819D14A5) * 0xD369FDC1) & 0xFFFFFFFF
        w2 = v ^ (v >> 16)
        v = ((m3 ^ 0xD369FDC1) * 0x501638AD) & 0xFFFFFFFF
        w3 = v ^ (v >> 16)
        v = ((m0 ^ 0x501638AD) * 0xA600C129) & 0xFFFFFFFF
        w4 = v ^ (v >> 16)
        v = ((m1 ^ 0xA600C129) * 0x8B0167F5) & 0xFFFFFFFF
        w5 = v ^ (v >> 16)
        v = ((m2 ^ 0x8B0167F5) * 0x5C1E2ED1) & 0xFFFFFFFF
        w6 = v ^ (v >> 16)
        v = ((m3 ^ 0x5C1E2ED1) * 0x301D747D) & 0xFFFFFFFF
        w7 = v ^ (v >> 16)
        initstate = (w0 | w1 << 32) << 64 | w2 | w3 << 32
        increment = (((w4 | w5 << 32) << 64 | w6 | w7 << 32) << 1 | 1) & _M128
        # pcg64_srandom_r: state 0, step, add the initial state, step
        state = ((increment + initstate) * _PCG64_MULTIPLIER + increment) & _M128
        self._bitgen.state = {"bit_generator": "PCG64",
                              "state": {"state": state, "inc": increment},
                              "has_uint32": 0, "uinteger": 0}
        return self._generator


def _frame_pool(seed: int, t_us: int) -> tuple[int, ...]:
    """The part of SeedSequence([seed, t_us, id])'s pool mixing that does not depend on id:
    the pool words 0, 1 and 3 after step 9 and the hashes steps 5 and 8 mix into word 2
    (the steps are mix_entropy's, in order: word i hashed into word j for i != j; the
    constants are _HA's, as literals)."""
    v = ((seed ^ 0x43B0D7E5) * 0xAE5A53A9) & 0xFFFFFFFF
    m0 = v ^ (v >> 16)
    v = ((t_us ^ 0xAE5A53A9) * 0x8488043D) & 0xFFFFFFFF
    m1 = v ^ (v >> 16)
    v = ((0 ^ 0x5A9057E1) * 0x9205B1D5) & 0xFFFFFFFF
    m3 = v ^ (v >> 16)
    v = ((m0 ^ 0x9205B1D5) * 0xE9096E59) & 0xFFFFFFFF
    m1 = (0xCA01F9DD * m1 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
    m1 ^= m1 >> 16
    v = ((m0 ^ 0xE9096E59) * 0x8D5CB6AD) & 0xFFFFFFFF
    h5 = v ^ (v >> 16)
    v = ((m0 ^ 0x8D5CB6AD) * 0x9BB16511) & 0xFFFFFFFF
    m3 = (0xCA01F9DD * m3 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
    m3 ^= m3 >> 16
    v = ((m1 ^ 0x9BB16511) * 0x00C238C5) & 0xFFFFFFFF
    m0 = (0xCA01F9DD * m0 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
    m0 ^= m0 >> 16
    v = ((m1 ^ 0x00C238C5) * 0x4D029A09) & 0xFFFFFFFF
    h8 = v ^ (v >> 16)
    v = ((m1 ^ 0x4D029A09) * 0xCC132E1D) & 0xFFFFFFFF
    m3 = (0xCA01F9DD * m3 - 0x4973F715 * (v ^ (v >> 16))) & 0xFFFFFFFF
    m3 ^= m3 >> 16
    return seed, t_us, m0, m1, m3, h5, h8


def _time_us(t_s: float) -> int:
    if isinstance(t_s, bool) or not math.isfinite(t_s) or t_s < 0.0:
        raise ValueError(f"t_s must be a finite time >= 0, got {t_s!r}")
    return int(round(t_s * 1e6))


def _vector3(name: str, value: Any) -> list[float]:
    """``_matrix(name, value, (3,))`` as Python floats: a float 3-vector array is only checked
    (finite), anything else goes through _matrix."""
    if type(value) is np.ndarray and value.shape == (3,) and value.dtype == np.float64:
        out: list[float] = value.tolist()
        if not (math.isfinite(out[0]) and math.isfinite(out[1]) and math.isfinite(out[2])):
            raise ValueError(f"{name} must be finite")
        return out
    return _matrix(name, value, (3,)).tolist()  # type: ignore[no-any-return]


def _norm3(v: list[float]) -> float:
    """``np.linalg.norm`` of a 3-vector: the square root of its 1-D dot (numpy's, in one
    call), as norm computes it."""
    a = np.array(v)
    return math.sqrt(float(_dot(a, a)))


def look_at(eye_m: Any, target_m: Any, up: Any = (0.0, 0.0, 1.0)) -> Mat:
    """``T_W_C`` of a camera at ``eye_m`` whose optical axis (C's z) points at ``target_m``,
    image x to the right and image y down with respect to the world direction ``up``.
    (Called every frame: the arithmetic of the array form, on Python floats where it rounds
    alike, the norms' dots numpy's.)"""
    e0, e1, e2 = _vector3("eye_m", eye_m)
    t0, t1, t2 = _vector3("target_m", target_m)
    z0, z1, z2 = t0 - e0, t1 - e1, t2 - e2
    length = _norm3([z0, z1, z2])
    if length < 1e-12:
        raise ValueError("target_m must differ from eye_m")
    z0, z1, z2 = z0 / length, z1 / length, z2 / length
    u0, u1, u2 = _vector3("up", up)
    # x = z cross up, as _cross computes it
    x0, x1, x2 = z1 * u2 - z2 * u1, z2 * u0 - z0 * u2, z0 * u1 - z1 * u0
    length = _norm3([x0, x1, x2])
    if length < 1e-9:
        raise ValueError("up must not be parallel to the viewing direction")
    x0, x1, x2 = x0 / length, x1 / length, x2 / length
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0  # z cross x
    return np.array([[x0, y0, z0, e0], [x1, y1, z1, e1], [x2, y2, z2, e2],
                     [0.0, 0.0, 0.0, 1.0]])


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
        pose = _rigid("Rectangle.pose", self.pose)
        pose.flags.writeable = False  # its own copy, read-only: cameras cache what follows
        object.__setattr__(self, "pose", pose)
        _positive("Rectangle.width_m", self.width_m)
        _positive("Rectangle.height_m", self.height_m)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)  # (a pickled or copied array comes back writeable)
        self.pose.flags.writeable = False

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
        pose = _rigid("Marker.pose", self.pose)
        pose.flags.writeable = False
        object.__setattr__(self, "pose", pose)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)  # (a pickled or copied array comes back writeable)
        self.pose.flags.writeable = False

    # Derived geometry is cached on the (frozen) marker: the cameras ask for it every frame,
    # and building it validated ``pose`` again each time. ``pose`` is the marker's own copy,
    # read-only, so what is cached from it (here and by AnalyticCamera, which keeps a scene's
    # arrays while its markers are the same objects) cannot go stale: a marker that moves is
    # a new Marker.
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
        # np.linalg.norm's arithmetic (the root of the 1-D dot) without its set-up
        t = np.asarray(self.translation_c_k_m, dtype=np.float64)
        return math.sqrt(float(_dot(t, t)))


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
    the one-vector form (the angle's norm as the 1-D dot, ``math`` sine and cosine, K² as a
    matrix product), for a frame's detections at once: the dot and K², which numpy rounds its
    own way, on stacks; the axis, the skew matrix and the sum, which round alike anywhere, on
    Python floats."""
    skews: list[float] = []
    weights: list[tuple[float, float]] = []
    for (r0, r1, r2), q in zip(rotvecs.tolist(), _dot(rotvecs, rotvecs).tolist(), strict=True):
        a = math.sqrt(q)  # (rounds as np.sqrt: correctly)
        if a < 1e-15:  # I + 0 K + 0 K² is the identity exactly
            skews += (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            weights.append((0.0, 0.0))
        else:
            k0, k1, k2 = r0 / a, r1 / a, r2 / a
            skews += (0.0, -k2, k1, k2, 0.0, -k0, -k1, k0, 0.0)
            weights.append((math.sin(a), 1.0 - math.cos(a)))
    kx = np.array(skews).reshape(-1, 3, 3)
    squares = (kx @ kx).reshape(-1, 9).tolist()
    out: list[float] = []
    for j, ((s, c), (q0, q1, q2, q3, q4, q5, q6, q7, q8)) in enumerate(
            zip(weights, squares, strict=True)):
        _, m1, m2, m3, _, m5, m6, m7, _ = skews[9 * j:9 * j + 9]
        # (I + s K) + c K², entry by entry, as numpy adds the three stacks
        out += (1.0 + s * 0.0 + c * q0, 0.0 + s * m1 + c * q1, 0.0 + s * m2 + c * q2,
                0.0 + s * m3 + c * q3, 1.0 + s * 0.0 + c * q4, 0.0 + s * m5 + c * q5,
                0.0 + s * m6 + c * q6, 0.0 + s * m7 + c * q7, 1.0 + s * 0.0 + c * q8)
    return np.array(out).reshape(-1, 3, 3)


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


#: The conservative occlusion pre-test (AnalyticCamera._occlusion_pairs) widens radii and
#: distances by this fraction and these absolute amounts (m, px), and leaves to the exact test
#: whatever reaches to within _NEAR_PLANE_M of the camera plane.
_SLACK = 1e-4
_SLACK_M = 1e-9
_SLACK_PX = 1e-6
_NEAR_PLANE_M = 1e-3
_HALF_DIAGONAL = math.sqrt(0.5)  # of a unit square
#: A dot of unit vectors on Python floats this close to its threshold is left to numpy's dot.
_CLOSE_CALL = 1e-12
#: px: a marker whose centre's pixel is this far outside the image has a corner outside.
_CENTRE_SLACK_PX = 1e-3


class _Scene:
    """A list of markers as :class:`AnalyticCamera` computes with it, kept from frame to frame
    while the markers are the same objects (a Marker is frozen and its pose read-only: one that
    moves is a new Marker, and :meth:`replaced` makes the scene with it): the poses
    (``T_W_K``) and the black squares' corners in K as stacks, the ids, and for the occlusion
    pre-test the distance from each centre to its farthest sight target (a corner of the
    black square) and the half diagonal of each sheet."""

    __slots__ = ("_half", "corners_k", "ids", "markers", "poses", "reach_m", "sheet_m")

    def __init__(self, markers: list[Marker]) -> None:
        self.markers = markers
        self.poses = np.array([m.pose for m in markers]).reshape(-1, 4, 4)
        self.corners_k = np.array([m.corners_k for m in markers]).reshape(-1, 4, 3)
        self.ids = [m.marker_id for m in markers]
        self.reach_m = [m.side_m * _HALF_DIAGONAL for m in markers]
        self.sheet_m = [math.hypot(*m.paper_half_m) for m in markers]
        self._half: Mat | None = None

    def replaced(self, markers: list[Marker], changed: list[int]) -> _Scene:
        """The scene of ``markers``, which are this scene's but at the indices ``changed``:
        a new scene (this one, which another thread may be using, is left as it is) that
        copies the rows it keeps."""
        out = _Scene.__new__(_Scene)
        out.markers = markers
        out.poses = self.poses.copy()
        out.corners_k = self.corners_k.copy()
        out.ids, out.reach_m, out.sheet_m = self.ids[:], self.reach_m[:], self.sheet_m[:]
        out._half = None
        for i in changed:
            marker = markers[i]
            out.poses[i] = marker.pose
            out.corners_k[i] = marker.corners_k
            out.ids[i] = marker.marker_id
            out.reach_m[i] = marker.side_m * _HALF_DIAGONAL
            out.sheet_m[i] = math.hypot(*marker.paper_half_m)
        return out

    def paper_half(self) -> Mat:
        """Half the (width, height) of each marker's sheet (n x 2), made when first asked."""
        if self._half is None:
            self._half = np.array([m.paper_half_m for m in self.markers]).reshape(-1, 2)
        return self._half


class AnalyticCamera(Camera):
    """Detections from geometry: the true ``T_C_K`` with seeded noise, for every marker that
    is in range, wholly in the image and in front of the camera, faces it within
    ``max_view_angle_rad``, appears at least ``min_side_px`` large, and has a clear line of
    sight to its centre and four corners; each such marker drops out with
    ``dropout_probability``.

    Speed (it runs every frame of every simulated flight): a frame costs about a tenth of a
    millisecond for a handful of markers. The arrays of a list of markers are kept while the
    markers are the same objects (:class:`_Scene`); the tests that round alike anywhere
    (comparisons, divisions, square roots) run on Python floats, and only the dot and matrix
    products, which numpy rounds its own way, on stacks, in the expressions of the per-marker
    test; a conservative pre-test on bounding balls leaves the exact occlusion test only the
    (candidate, sheet) pairs that could block (usually none); the noise streams are seeded by
    :class:`_NoiseStreams`. The decisions and detections are the per-marker test's, bit for
    bit (tests/test_camera.py checks them against it on random scenes)."""

    def __init__(self, intrinsics: PinholeIntrinsics, *, seed: int = 0,
                 occluders: Sequence[Rectangle] = (), noise: AnalyticNoise | None = None
                 ) -> None:
        super().__init__(intrinsics, seed=seed, occluders=occluders)
        self.noise = noise if noise is not None else AnalyticNoise()
        self._occluder_cache: \
            tuple[tuple[Rectangle, ...], Mat, Mat, Mat, list[float], Mat] | None = None
        self._pixel_cache: tuple[PinholeIntrinsics, tuple[float, ...]] | None = None
        self._pixel_array_cache: tuple[PinholeIntrinsics, Mat, Mat] | None = None
        self._scene_cache: _Scene | None = None
        self._streams = _NoiseStreams()

    def visible(self, marker: Marker, markers: Sequence[Marker], camera_pose: Mat) -> bool:
        """The noise-free visibility test (field of view, range, angle, size, occlusion) of
        ``marker`` among ``markers`` (which occlude it; ``marker`` itself is skipped)."""
        scene = _Scene([marker, *(m for m in markers if m is not marker)])
        t_w_c = np.asarray(camera_pose, dtype=np.float64)
        return 0 in self._visible(scene, t_w_c, _invert(t_w_c))[0]

    def _scene(self, markers: Sequence[Marker]) -> _Scene:
        """The :class:`_Scene` of ``markers`` (checked: Marker objects, unique ids): the last
        call's while they are the same objects, in the same order; with the rows of the few
        that are new (a package that moved) replaced in a copy."""
        if not isinstance(markers, (list, tuple)):
            markers = list(markers)
        cached = self._scene_cache
        if cached is not None and len(markers) == len(cached.markers):
            if all(map(operator.is_, markers, cached.markers)):
                return cached
            checked = _check_markers(markers)
            changed = [i for i, (new, old) in enumerate(zip(checked, cached.markers, strict=True))
                       if new is not old]
            scene = (cached.replaced(checked, changed) if len(changed) <= 2
                     else _Scene(checked))
        else:
            scene = _Scene(_check_markers(markers))
        self._scene_cache = scene
        return scene

    def _visible(self, sc: _Scene, t_w_c: Mat, t_c_w: Mat) -> tuple[list[int], Mat]:
        """The indices of the markers of ``sc`` that pass :meth:`visible` (each occluded by
        the occluders and the other markers' sheets), in scene order, and every marker's
        ``T_C_K`` (n x 4 x 4).

        The per-marker test's arithmetic: ``T_C_K``, the centre distance (the 1-D dot), the
        corners in C and the facing dot as the same numpy products on stacks (matmul of a
        stack runs the 2-D product per matrix; a (1 x 3) @ (3 x 1) stack is the 1-D dot); the
        range, projection, image, edge and angle tests on the Python floats of those products,
        which round as numpy's element-wise operations do."""
        n = len(sc.markers)
        if n == 0:
            return [], np.zeros((0, 4, 4))
        cfg = self.noise
        fx, fy, cx, cy, u_max, v_max = self._pixels()
        t_c_k = t_c_w @ sc.poses
        trans = t_c_k[:, :3, 3]
        distance = np.sqrt(_dot(trans, trans))
        corners_c = sc.corners_k @ np.swapaxes(t_c_k[:, :3, :3], 1, 2) + trans[:, None, :]
        dist = distance.tolist()
        corners = corners_c.tolist()
        lo, hi = cfg.min_range_m, cfg.max_range_m
        centres = trans.tolist()
        z_axes = t_c_k[:, :3, 2].tolist()
        cos_max = math.cos(cfg.max_view_angle_rad)
        min_side = cfg.min_side_px
        u_lo, u_hi = -0.5 - _CENTRE_SLACK_PX, u_max + _CENTRE_SLACK_PX
        v_lo, v_hi = -0.5 - _CENTRE_SLACK_PX, v_max + _CENTRE_SLACK_PX
        candidates: list[int] = []
        boxes: list[tuple[float, float, float, float, float]] = []
        for i in range(n):
            d = dist[i]
            if not lo <= d <= hi:
                continue
            (_, _, z0), (_, _, z1), (_, _, z2), (_, _, z3) = corners[i]
            if not (z0 > 1e-6 and z1 > 1e-6 and z2 > 1e-6 and z3 > 1e-6):
                continue  # behind the camera or in its plane
            x, y, z = centres[i]
            # A quick no: the centre's pixel, a mean of the corners' (weighted by depth), well
            # outside the image puts a corner outside (within 1e-3 px it is left to the test).
            if z > _NEAR_PLANE_M and not (u_lo <= fx * x / z + cx <= u_hi
                                          and v_lo <= fy * y / z + cy <= v_hi):
                continue
            # not too oblique, not its back: the marker's z against the line of sight (the
            # unit vector to the camera as numpy divides it; the dot of two unit vectors on
            # Python floats is within 1e-15 of numpy's, which decides when that is too close)
            a, b, c = z_axes[i]
            cos_view = a * (-x / d) + b * (-y / d) + c * (-z / d)
            if abs(cos_view - cos_max) <= _CLOSE_CALL:
                cos_view = float(_dot(t_c_k[[i], :3, 2], -trans[[i]] / distance[[i], None])[0])
            if not cos_view >= cos_max:
                continue
            # every corner in the image: (f * x / z + c) per axis, PinholeIntrinsics.project
            (x0, y0, z0), (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = corners[i]
            u0, v0 = fx * x0 / z0 + cx, fy * y0 / z0 + cy
            u1, v1 = fx * x1 / z1 + cx, fy * y1 / z1 + cy
            u2, v2 = fx * x2 / z2 + cx, fy * y2 / z2 + cy
            u3, v3 = fx * x3 / z3 + cx, fy * y3 / z3 + cy
            if not (-0.5 <= u0 <= u_max and -0.5 <= u1 <= u_max and -0.5 <= u2 <= u_max
                    and -0.5 <= u3 <= u_max and -0.5 <= v0 <= v_max and -0.5 <= v1 <= v_max
                    and -0.5 <= v2 <= v_max and -0.5 <= v3 <= v_max):
                continue
            # the shortest edge, each corner from the one before it
            du0, dv0, du1, dv1 = u0 - u3, v0 - v3, u1 - u0, v1 - v0
            du2, dv2, du3, dv3 = u2 - u1, v2 - v1, u3 - u2, v3 - v2
            if not min(math.sqrt(du0 * du0 + dv0 * dv0), math.sqrt(du1 * du1 + dv1 * dv1),
                       math.sqrt(du2 * du2 + dv2 * dv2),
                       math.sqrt(du3 * du3 + dv3 * dv3)) >= min_side:
                continue
            candidates.append(i)
            # (min and max as comparisons: a third of the cost of the builtins' calls)
            a, b = (u0, u1) if u0 < u1 else (u1, u0)
            c, e = (u2, u3) if u2 < u3 else (u3, u2)
            u_min, u_max_i = a if a < c else c, b if b > e else e
            a, b = (v0, v1) if v0 < v1 else (v1, v0)
            c, e = (v2, v3) if v2 < v3 else (v3, v2)
            v_min, v_max_i = a if a < c else c, b if b > e else e
            a, c = z0 if z0 < z1 else z1, z2 if z2 < z3 else z3
            boxes.append((u_min, u_max_i, v_min, v_max_i, a if a < c else c))
        if not candidates:
            return [], t_c_k
        pairs = self._occlusion_pairs(sc, t_c_w, candidates, boxes, dist, centres, z_axes)
        if not pairs:
            return candidates, t_c_k
        blocked = self._occluded(sc, pairs, t_w_c[:3, 3])
        return [i for i in candidates if i not in blocked], t_c_k

    def _occlusion_pairs(self, sc: _Scene, t_c_w: Mat, candidates: list[int],
                         boxes: list[tuple[float, float, float, float, float]],
                         dist: list[float], centres: list[list[float]],
                         z_axes: list[list[float]]) -> dict[int, list[int]]:
        """For each candidate (a scene index), the sheets (0..k-1 the occluders, then k + j
        marker j's sheet) that could block one of its sight lines: a conservative pre-test in
        the camera frame, on balls around each sheet, that keeps every pair the exact test
        could find blocked. A blocking point lies on a sight line from the eye, so it shows at
        the pixel of a sight target (inside the box of the candidate's image corners, the
        centre included) and is nearer than the target (at most the centre distance plus the
        black square's half diagonal); and it lies on the sheet, so within the sheet's ball:
        no farther from the sheet centre's pixel than the ball's image radius (f r d / (z (z -
        r)) along each axis, for a ball wholly in front of the camera), no nearer than its
        centre distance less its radius, and in front of the camera. A ball reaching to within
        1 mm of the camera plane, or a candidate's corner that near, is left to the exact test.
        Radii and distances are widened by :data:`_SLACK` and :data:`_SLACK_M`, pixels by
        :data:`_SLACK_PX`: far above the rounding of either test, and of a rotation that is
        orthonormal only to the 1e-6 :func:`_rigid` accepts."""
        fx, fy, cx, cy, _, _ = self._pixels()
        widen, shrink, inf = 1.0 + _SLACK, 1.0 - _SLACK, math.inf
        # centre and normal in C, distance, radius
        sheets: list[tuple[list[float], list[float], float, float]] = []
        if self.occluders:
            _, _, occluder_centres, occluder_radii, occluder_normals = self._occluder_arrays()
            rotation = t_c_w[:3, :3].T
            in_camera = (occluder_centres @ rotation + t_c_w[:3, 3]).tolist()
            sheets = [(c, n, math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), r)
                      for c, n, r in zip(in_camera, (occluder_normals @ rotation).tolist(),
                                         occluder_radii, strict=True)]
        sheets.extend(zip(centres, z_axes, dist, sc.sheet_m, strict=True))
        # each candidate's sight targets: the box of their pixels (any pixel if a corner is
        # near the camera plane) and their farthest distance; then the union of those
        own = len(self.occluders)
        targets = []
        all_u_lo = all_v_lo = inf
        all_u_hi = all_v_hi = all_far = -inf
        for i, (u_lo, u_hi, v_lo, v_hi, z_min) in zip(candidates, boxes, strict=True):
            if z_min < _NEAR_PLANE_M:
                u_lo, u_hi, v_lo, v_hi = -inf, inf, -inf, inf
            far = (dist[i] + sc.reach_m[i]) * widen + _SLACK_M
            targets.append((own + i, u_lo, u_hi, v_lo, v_hi, far, centres[i], dist[i],
                            sc.reach_m[i] * widen + _SLACK_M))
            if u_lo < all_u_lo:
                all_u_lo = u_lo
            if u_hi > all_u_hi:
                all_u_hi = u_hi
            if v_lo < all_v_lo:
                all_v_lo = v_lo
            if v_hi > all_v_hi:
                all_v_hi = v_hi
            if far > all_far:
                all_far = far
        # each sheet's ball: in front of the camera, nearer than a target, its image (a box
        # around the centre's pixel, any pixel when it reaches the camera plane) over a box
        pairs: dict[int, list[int]] = {}
        for g, ((x, y, z), (nx, ny, nz), d, r) in enumerate(sheets):
            r = r * widen + _SLACK_M
            if z + r < 0.0:
                continue  # wholly behind the camera: cannot hide what is in front of it
            near = d * shrink - r - _SLACK_M
            if near >= all_far:
                continue
            if z - r < _NEAR_PLANE_M:
                a, b, c, e = -inf, inf, -inf, inf
            else:
                k = r * d / (z * (z - r)) * widen
                u, v = fx * x / z + cx, fy * y / z + cy
                ku, kv = fx * k + _SLACK_PX, fy * k + _SLACK_PX
                a, b, c, e = u - ku, u + ku, v - kv, v + kv
                if b < all_u_lo or a > all_u_hi or e < all_v_lo or c > all_v_hi:
                    continue
            eye_side = -(nx * x + ny * y + nz * z)  # the eye's height over the sheet's plane
            off_plane = abs(eye_side) > _SLACK * d + _SLACK_M
            for own_sheet, u_lo, u_hi, v_lo, v_hi, far, (xi, yi, zi), di, reach in targets:
                if not (near < far and a <= u_hi and u_lo <= b and c <= v_hi and v_lo <= e
                        and g != own_sheet):
                    continue
                if off_plane:
                    # every sight target (within reach of the candidate's centre) on the
                    # eye's side of the sheet's plane: no sight line crosses it
                    side = nx * (xi - x) + ny * (yi - y) + nz * (zi - z)
                    if side * eye_side > 0.0 and abs(side) > reach + _SLACK * (d + di):
                        continue
                pairs.setdefault(own_sheet - own, []).append(g)
        return pairs

    def _occluded(self, sc: _Scene, pairs: dict[int, list[int]], eye: Mat) -> set[int]:
        """The candidates of ``pairs`` (scene index -> sheets, as :meth:`_occlusion_pairs`
        gives them) that one of their sheets hides: the sight lines from the eye to each
        one's centre and corners against those sheets, in the per-marker test's arithmetic
        (a sheet's pose is its marker's). The other pairs of the stacks are masked out (the
        pre-test found that they cannot block)."""
        cand = list(pairs)
        occluder_poses, occluder_half, _, _, _ = self._occluder_arrays()
        cols = sorted({g for sheets in pairs.values() for g in sheets})
        column = {g: c for c, g in enumerate(cols)}
        mask = np.zeros((len(cand), len(cols)), dtype=bool)
        for row, i in enumerate(cand):
            mask[row, [column[g] for g in pairs[i]]] = True
        rect_poses = np.concatenate([occluder_poses, sc.poses])[cols]  # (b, 4, 4)
        half = np.concatenate([occluder_half, sc.paper_half()])[cols]  # (b, 2)
        normals = rect_poses[:, :3, 2]
        centres = rect_poses[:, :3, 3]
        targets = np.array([sc.markers[i].sight_targets_w for i in cand])  # (c, 5, 3)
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
        blocked &= mask[:, None, :]
        return {cand[row] for row in np.flatnonzero(blocked.any(axis=(1, 2))).tolist()}

    def _pixels(self) -> tuple[float, float, float, float, float, float]:
        """fx, fy, cx, cy and the last pixel centres w - 0.5, h - 0.5 of :attr:`intrinsics`
        (again if it is replaced)."""
        intr = self.intrinsics
        cached = self._pixel_cache
        if cached is None or cached[0] is not intr:
            cached = self._pixel_cache = (intr, (
                intr.fx_px, intr.fy_px, intr.cx_px, intr.cy_px, intr.width_px - 0.5,
                intr.height_px - 0.5))
        return cached[1]  # type: ignore[return-value]

    def _pixel_arrays(self) -> tuple[Mat, Mat]:
        """(fx, fy) and (cx, cy) of :attr:`intrinsics` as arrays (again if it is replaced)."""
        intr = self.intrinsics
        cached = self._pixel_array_cache
        if cached is None or cached[0] is not intr:
            cached = self._pixel_array_cache = (intr, np.array([intr.fx_px, intr.fy_px]),
                                                np.array([intr.cx_px, intr.cy_px]))
        return cached[1], cached[2]

    def _occluder_arrays(self) -> tuple[Mat, Mat, Mat, list[float], Mat]:
        """The fixed occluders' poses (k x 4 x 4), half (width, height) (k x 2), centres
        (k x 3), half diagonals and normals (k x 3), made once (and again if
        :attr:`occluders` is replaced)."""
        rects = self.occluders
        cached = self._occluder_cache
        if cached is None or cached[0] is not rects:
            poses = np.array([r.pose for r in rects]).reshape(-1, 4, 4)
            cached = self._occluder_cache = (
                rects, poses,
                np.array([(r.width_m / 2.0, r.height_m / 2.0) for r in rects]).reshape(-1, 2),
                poses[:, :3, 3].copy(), [math.hypot(r.width_m, r.height_m) / 2.0 for r in rects],
                poses[:, :3, 2].copy())
        return cached[1], cached[2], cached[3], cached[4], cached[5]

    def detect(self, t_s: float, markers: Sequence[Marker], camera_pose: Any
               ) -> list[MarkerDetection]:
        t_us = _time_us(t_s)
        sc = self._scene(markers)
        t_w_c, t_c_w = _rigid_and_inverse("camera_pose", camera_pose)
        seen, t_c_k = self._visible(sc, t_w_c, t_c_w)
        if not seen:
            return []
        cfg = self.noise
        ids = sc.ids
        seen.sort(key=ids.__getitem__)
        streams, seed, dropout = self._streams, self.seed, cfg.dropout_probability
        draws = np.empty((len(seen), 6))  # per kept marker: position, then rotation noise
        kept: list[int] = []
        for i in seen:
            # Each marker's noise comes from its own (seed, t, id) stream, so not drawing it
            # for a marker out of sight changes no other marker's detection.
            rng = streams(seed, t_us, ids[i])
            if rng.random() < dropout:
                continue
            rng.standard_normal(out=draws[len(kept)])  # standard_normal(3) twice, in one
            kept.append(i)
        if not kept:
            return []
        # The noisy poses of all the kept markers as stacks (each product the same as for one
        # marker alone: matmul on a stack runs the 2-D product per matrix).
        noise = draws[:len(kept)]
        t_c_k = t_c_k[kept]
        rotation = _rotations_from_vectors(cfg.orientation_noise_rad
                                           * noise[:, 3:]) @ t_c_k[:, :3, :3]
        translation = t_c_k[:, :3, 3] + cfg.position_noise_m * noise[:, :3]
        corners_c = (sc.corners_k[kept] @ np.swapaxes(rotation, 1, 2)
                     + translation[:, None, :])
        focal, centre = self._pixel_arrays()
        corners = focal * corners_c[:, :, :2] / corners_c[:, :, 2:] + centre  # as project()
        t = float(t_s)
        return [MarkerDetection(ids[i], r, p, c, t)
                for i, r, p, c in zip(kept, rotation, translation, corners, strict=True)]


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
