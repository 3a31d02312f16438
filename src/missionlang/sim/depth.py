"""The simulated depth sensor and the least-squares plane fit of the ROI tracker (paper VII-A).

Owns :class:`DepthSensor`, a stereo depth camera (the paper's Intel RealSense) reduced to what
the sensor-placement task uses: ``measure(t_s, region, camera_pose)`` casts one ray per pixel of
a (subsampled) pinhole grid, keeps the rays that hit the front face of a planar region of
interest (a :class:`~missionlang.sim.camera.Rectangle` on a wall) within the sensor's range,
and returns the hit points in the camera frame with seeded noise along each ray; and
:func:`fit_plane`, the least-squares plane through a point cloud (``normal, offset,
residual_rms``), whose result the visual servo drives to (paper section VII-A).

Frames as in :mod:`missionlang.sim.camera`: ``camera_pose`` is ``T_W_C`` with C the optical
frame (x right, y down, z along the optical axis); the points are in C. The region's z axis is
the normal of its visible face: rays that meet the plane from behind it see nothing.

Noise: each point moves along its ray by ``N(0, sigma)`` with ``sigma = depth_noise_m +
depth_noise_per_m2 * z^2`` (stereo depth error grows with the square of the depth), drawn from
``SeedSequence([seed, t_us])``, so a seed, a time and a scene give the same cloud.

Imports numpy and :mod:`missionlang.sim.camera` (its geometry only, never cv2). Must not import
pymunk, the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from missionlang.sim.camera import PinholeIntrinsics, Rectangle, _invert, _rigid, _time_us

__all__ = ["DepthSensor", "DepthSensorConfig", "fit_plane"]

Vec = npt.NDArray[np.float64]
Mat = npt.NDArray[np.float64]


@dataclass(frozen=True)
class DepthSensorConfig:
    """Resolution, range and noise of a :class:`DepthSensor`. Defaults (mine) are a RealSense
    D435-like 87 deg x 58 deg depth camera sampled on an 80 x 48 grid."""

    width_px: int = 80
    height_px: int = 48
    horizontal_fov_rad: float = math.radians(87.0)
    min_range_m: float = 0.2
    max_range_m: float = 4.0
    depth_noise_m: float = 0.002
    depth_noise_per_m2: float = 0.001

    def __post_init__(self) -> None:
        for name in ("horizontal_fov_rad", "max_range_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("min_range_m", "depth_noise_m", "depth_noise_per_m2"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.min_range_m >= self.max_range_m:
            raise ValueError("min_range_m must be < max_range_m")
        PinholeIntrinsics.from_fov(self.width_px, self.height_px, self.horizontal_fov_rad)

    @property
    def intrinsics(self) -> PinholeIntrinsics:
        return PinholeIntrinsics.from_fov(self.width_px, self.height_px,
                                          self.horizontal_fov_rad)


class DepthSensor:
    """A depth camera looking at one planar region of interest (see the module docstring)."""

    def __init__(self, config: DepthSensorConfig | None = None, *, seed: int = 0) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        self.config = config if config is not None else DepthSensorConfig()
        self.seed = seed
        intr = self.config.intrinsics
        u, v = np.meshgrid(np.arange(intr.width_px), np.arange(intr.height_px))
        # ray directions in C with unit z (so the ray parameter is the depth z)
        self._rays = np.column_stack([((u - intr.cx_px) / intr.fx_px).ravel(),
                                      ((v - intr.cy_px) / intr.fy_px).ravel(),
                                      np.ones(u.size)])

    def measure(self, t_s: float, region: Rectangle, camera_pose: Any) -> Mat:
        """The noisy points (N x 3, camera frame, m) of ``region`` seen from ``camera_pose``
        (``T_W_C``); an empty 0 x 3 array when it is out of view, out of range or seen from
        behind. Points are in row-major pixel order."""
        t_us = _time_us(t_s)
        if not isinstance(region, Rectangle):
            raise ValueError(f"region must be a Rectangle, got {region!r}")
        cfg = self.config
        t_c_r = _invert(_rigid("camera_pose", camera_pose)) @ region.pose
        normal, centre = t_c_r[:3, 2], t_c_r[:3, 3]
        denom = self._rays @ normal
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = float(normal @ centre) / denom
        hit = (denom < -1e-12) & (depth > 0.0)  # the ray meets the front face ahead
        points = self._rays * np.where(hit, depth, 0.0)[:, None]
        local = (points - centre) @ t_c_r[:3, :3]
        ranges = np.linalg.norm(points, axis=1)
        hit &= (np.abs(local[:, 0]) <= region.width_m / 2.0) \
            & (np.abs(local[:, 1]) <= region.height_m / 2.0) \
            & (ranges >= cfg.min_range_m) & (ranges <= cfg.max_range_m)
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, t_us]))
        draws = rng.standard_normal(len(self._rays))  # one per pixel: stable across scenes
        selected = points[hit]
        z = selected[:, 2]
        sigma = cfg.depth_noise_m + cfg.depth_noise_per_m2 * z ** 2
        unit = selected / np.linalg.norm(selected, axis=1)[:, None]
        return selected + unit * (sigma * draws[hit])[:, None]


def fit_plane(points: Any) -> tuple[Vec, float, float]:
    """The least-squares plane ``normal . p = offset`` through ``points`` (N x 3, N >= 3, not
    collinear): the unit normal minimising the squared orthogonal distances (the smallest
    singular vector of the centred points), oriented towards the origin of the points' frame
    (towards the sensor for a camera-frame cloud, so ``offset = -distance <= 0``), and the RMS of
    the orthogonal residuals (m)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 3:
        raise ValueError(f"points must be an N x 3 array with N >= 3, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    centroid = p.mean(axis=0)
    centred = p - centroid
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    scale = max(float(singular[0]), 1e-300)
    if singular[1] / scale < 1e-9:
        raise ValueError("points are collinear (or coincident): no unique plane")
    normal = vt[2]
    if float(normal @ centroid) > 0.0:
        normal = -normal
    offset = float(normal @ centroid)
    residual_rms = float(np.sqrt(np.mean((centred @ normal) ** 2)))
    return normal, offset, residual_rms
