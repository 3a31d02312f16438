"""Video of a ``sim`` run: a :class:`~missionlang.viz.scene.Scene` drawn with OpenCV, frames at
a fixed rate of mission time.

Owns :class:`View` (the fixed world-to-pixel mapping, fitted once to a scene's ``bounds_m``:
uniform scale, z up, the ground at the bottom), :func:`render` (a pure function from a scene,
the state name and the mission time to a BGR image), :func:`video_codec` (the file suffixes and
their codecs: ``.mp4`` mp4v, ``.avi`` MJPG) and :class:`VideoRecorder`, the runner's
``on_tick`` callback that captures the adapter's scene and writes frame ``k`` at mission time
``k / fps`` with ``cv2.VideoWriter`` (so a 60 s mission gives a 60 s video whatever the wall
speed). The same world, seed and commands give the same frames.

Imports cv2, numpy, the ``sim`` adapter's class and :mod:`missionlang.viz.scene`; the CLI
imports this module only when ``--video`` is given. Must not import the interpreter, the
runner, the CLI or matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from missionlang.adapters.base import Adapter
from missionlang.adapters.sim import SimAdapter
from missionlang.viz.scene import SLOT_LABEL_HEIGHT_M, Box, Point, Scene, capture

__all__ = ["CODECS", "DEFAULT_FPS", "DEFAULT_SIZE_PX", "View", "VideoRecorder", "render",
           "video_codec"]

CODECS: dict[str, str] = {".mp4": "mp4v", ".avi": "MJPG"}
DEFAULT_FPS = 30.0
DEFAULT_SIZE_PX = (960, 540)

Image = npt.NDArray[np.uint8]
Colour = tuple[int, int, int]  # BGR

_SHIFT = 4  # cv2's fixed-point bits: sub-pixel positions, so slow motion does not jitter
_ONE = 1 << _SHIFT
_AA = cv2.LINE_AA
_FONT = cv2.FONT_HERSHEY_SIMPLEX

_SKY: Colour = (250, 244, 236)
_BAND: Colour = (232, 232, 232)
_INK: Colour = (40, 40, 40)
_GROUND: Colour = (110, 140, 165)
_TABLE: Colour = (70, 115, 160)
_BOARD: Colour = (95, 95, 115)
_WALL: Colour = (150, 150, 150)
_ROI: Colour = (70, 190, 70)
_LINK: Colour = (0, 140, 255)
_ROTOR: Colour = (160, 160, 160)
_VEHICLE: Colour = (55, 55, 55)
_HELD: Colour = (0, 215, 255)
_PAD_ENGAGED: Colour = (40, 40, 220)
_PAYLOAD: Colour = (190, 70, 190)
_PLATE: Colour = (255, 255, 255)
# Packages are drawn in the colour they are named after, when they are.
_NAMED: dict[str, Colour] = {"red": (60, 60, 210), "green": (70, 165, 60),
                             "blue": (200, 120, 40), "yellow": (40, 200, 230),
                             "orange": (30, 140, 240), "purple": (160, 70, 140)}
_PALETTE: tuple[Colour, ...] = ((160, 120, 60), (60, 160, 160), (120, 80, 180), (90, 90, 200))

# Vehicle drawing (mine): a bar 4 cm thick along the body, a 20 cm hub, and at each end a motor
# post and a 24 cm rotor disc seen edge-on.
_BAR_THICKNESS_M = 0.04
_HUB_LENGTH_M = 0.2
_ROTOR_HALF_SPAN_M = 0.12
_ROTOR_HEIGHT_M = 0.06
_WALL_THICKNESS_M = 0.12
_ROI_DEPTH_M = 0.03


@dataclass(frozen=True)
class View:
    """Pixel ``(u, v)`` of world point ``(x, z)``: ``u = (x - x0_m) * scale``,
    ``v = (z0_m - z) * scale`` (u right, v down: z is up in the image)."""

    width_px: int
    height_px: int
    scale_px_per_m: float
    x0_m: float  # the world x at the image's left edge
    z0_m: float  # the world z at the image's top edge

    @classmethod
    def fit(cls, bounds_m: tuple[float, float, float, float],
            size_px: tuple[int, int] = DEFAULT_SIZE_PX, *, margin_px: int = 10,
            top_band_px: int = 40) -> View:
        """The largest uniform scale that shows ``bounds_m`` (x_min, x_max, z_min, z_max)
        below a text band of ``top_band_px``: centred in x, ``z_min`` at the bottom margin
        (spare height goes to the sky)."""
        width, height = size_px
        x_min, x_max, z_min, z_max = bounds_m
        if not (x_max > x_min and z_max > z_min):
            raise ValueError(f"bounds_m must have x_max > x_min and z_max > z_min, got "
                             f"{bounds_m!r}")
        scale = min((width - 2 * margin_px) / (x_max - x_min),
                    (height - top_band_px - 2 * margin_px) / (z_max - z_min))
        x0 = (x_min + x_max) / 2 - width / 2 / scale
        z0 = z_min + (height - margin_px) / scale
        return cls(width, height, scale, x0, z0)

    def px(self, point_m: Point) -> tuple[float, float]:
        return ((point_m[0] - self.x0_m) * self.scale_px_per_m,
                (self.z0_m - point_m[1]) * self.scale_px_per_m)

    def metres(self, length_m: float) -> float:
        return length_m * self.scale_px_per_m


def video_codec(path: Path) -> str:
    """The fourcc for ``path``'s suffix; ``ValueError`` with the supported ones otherwise."""
    codec = CODECS.get(path.suffix.lower())
    if codec is None:
        shown = f"'{path.suffix}'" if path.suffix else "no suffix"
        raise ValueError(f"cannot write a video with {shown}; name the file .mp4 (mp4v) "
                         "or .avi (MJPG)")
    return codec


# ---------------------------------------------------------------------- drawing
def _fixed(view: View, point_m: Point) -> tuple[int, int]:
    u, v = view.px(point_m)
    return round(u * _ONE), round(v * _ONE)


def _poly(image: Image, view: View, points: Sequence[Point], fill: Colour | None,
          outline: Colour | None = None, thickness: int = 1) -> None:
    pts = np.array([_fixed(view, p) for p in points], dtype=np.int32).reshape(-1, 1, 2)
    if fill is not None:
        cv2.fillPoly(image, [pts], fill, _AA, _SHIFT)
    if outline is not None:
        cv2.polylines(image, [pts], True, outline, thickness, _AA, _SHIFT)


def _line(image: Image, view: View, a: Point, b: Point, colour: Colour, thickness: int) -> None:
    cv2.line(image, _fixed(view, a), _fixed(view, b), colour, thickness, _AA, _SHIFT)


def _disc(image: Image, view: View, centre: Point, radius_px: float, colour: Colour,
          thickness: int = -1) -> None:
    cv2.circle(image, _fixed(view, centre), round(radius_px * _ONE), colour, thickness, _AA,
               _SHIFT)


def _text(image: Image, text: str, origin_px: tuple[float, float], colour: Colour,
          scale: float = 0.5, thickness: int = 1, *, centred: bool = False) -> None:
    """``text`` with its baseline's left end at ``origin_px`` (or centred on it)."""
    u, v = origin_px
    if centred:
        (w, h), _ = cv2.getTextSize(text, _FONT, scale, thickness)
        u, v = u - w / 2, v + h / 2
    cv2.putText(image, text, (round(u), round(v)), _FONT, scale, colour, thickness, _AA)


def _package_colour(name: str, index: int) -> Colour:
    return _NAMED.get(name.lower(), _PALETTE[index % len(_PALETTE)])


def _draw_static(image: Image, view: View, scene: Scene) -> None:
    ground_v = view.px((0.0, 0.0))[1]
    cv2.rectangle(image, (0, round(ground_v)), (view.width_px, view.height_px), _GROUND, -1)
    cv2.line(image, (0, round(ground_v)), (view.width_px, round(ground_v)), _INK, 1, _AA)
    for a, b in scene.table_legs:
        _line(image, view, a, b, _TABLE, max(2, round(view.metres(0.03))))
    if scene.table is not None:
        _poly(image, view, scene.table.corners_m(), _TABLE, _INK)
    for board in scene.shelf_boards:
        _poly(image, view, board.corners_m(), _BOARD, _INK)
    for slot in scene.slots:
        for edge in (-1.0, 1.0):  # the slot's ends, as ticks on the board
            x = slot.x_m + edge * slot.width_m / 2
            _line(image, view, (x, slot.z_m), (x, slot.z_m + 0.02), _INK, 1)
        plate = Box((slot.x_m, slot.z_m + SLOT_LABEL_HEIGHT_M), (min(slot.width_m, 0.14), 0.07))
        _poly(image, view, plate.corners_m(), _PLATE, _INK)
        _text(image, str(slot.marker_id), view.px(plate.center_m), _INK, 0.45, 1,
              centred=True)
    if scene.wall is not None:
        wall = scene.wall
        top = view.z0_m
        _poly(image, view, [(wall.x_m, 0.0), (wall.x_m + _WALL_THICKNESS_M, 0.0),
                            (wall.x_m + _WALL_THICKNESS_M, top), (wall.x_m, top)], _WALL, _INK)
        lo, hi = wall.roi_m
        _poly(image, view, [(wall.x_m, lo), (wall.x_m + _ROI_DEPTH_M, lo),
                            (wall.x_m + _ROI_DEPTH_M, hi), (wall.x_m, hi)], _ROI, _INK)
        u, v = view.px((wall.x_m + _WALL_THICKNESS_M / 2 + _ROI_DEPTH_M / 2, (lo + hi) / 2))
        _text(image, "ROI", (u, v), _PLATE, 0.4, 1, centred=True)


def _draw_packages(image: Image, view: View, scene: Scene) -> None:
    for i, package in enumerate(scene.packages):
        box = package.box
        outline, thickness = (_HELD, 2) if package.attached else (_INK, 1)
        _poly(image, view, box.corners_m(), _package_colour(package.name, i), outline,
              thickness)
        hz = box.size_m[1] / 2
        marker = min(0.05, box.size_m[0])  # the printed marker on the top face
        _line(image, view, box.at(-marker / 2, hz), box.at(marker / 2, hz), _INK, 3)
        _text(image, str(package.marker_id), view.px(box.center_m), _PLATE, 0.4, 1,
              centred=True)


def _draw_vehicle(image: Image, view: View, scene: Scene) -> None:
    shoulder, elbow, tip = scene.arm
    _line(image, view, shoulder, elbow, _LINK, max(3, round(view.metres(0.02))))
    _line(image, view, elbow, tip, _LINK, max(2, round(view.metres(0.015))))
    for joint in (shoulder, elbow):
        _disc(image, view, joint, 4, _INK)
    for top, foot in scene.landing_gear:
        _line(image, view, top, foot, _VEHICLE, max(2, round(view.metres(0.012))))
    body = scene.vehicle
    length = body.size_m[0]
    half = length / 2
    bar = Box(body.center_m, (length, _BAR_THICKNESS_M), body.angle_rad)
    hub = Box(body.center_m, (_HUB_LENGTH_M, body.size_m[1]), body.angle_rad)
    for side in (-1.0, 1.0):
        x = side * (half - 0.02)
        _line(image, view, body.at(x, 0.0), body.at(x, _ROTOR_HEIGHT_M), _VEHICLE, 3)
        _line(image, view, body.at(x - _ROTOR_HALF_SPAN_M, _ROTOR_HEIGHT_M),
              body.at(x + _ROTOR_HALF_SPAN_M, _ROTOR_HEIGHT_M), _ROTOR, 4)
    _poly(image, view, bar.corners_m(), _VEHICLE)
    _poly(image, view, hub.corners_m(), _VEHICLE, _INK)
    pad = max(4.0, view.metres(scene.gripper_pad_radius_m))
    _disc(image, view, tip, pad, _PAD_ENGAGED if scene.gripper_engaged else _INK)


def _fitted(text: str, width_px: float, scale: float, thickness: int) -> str:
    """``text``, cut at the front to fit in ``width_px`` (the innermost state name is the
    end of a qualified name)."""
    if cv2.getTextSize(text, _FONT, scale, thickness)[0][0] <= width_px:
        return text
    for start in range(1, len(text)):
        cut = "..." + text[start:]
        if cv2.getTextSize(cut, _FONT, scale, thickness)[0][0] <= width_px:
            return cut
    return "..."


def _draw_overlay(image: Image, view: View, scene: Scene, state: str, t: float) -> None:
    cv2.rectangle(image, (0, 0), (view.width_px, 34), _BAND, -1)
    cv2.line(image, (0, 34), (view.width_px, 34), (200, 200, 200), 1)
    _text(image, f"t = {t:.2f} s", (10, 24), _INK, 0.6, 1)
    bar_px = view.metres(1.0)  # a 1 m scale bar, top right
    right = view.width_px - 14
    left = right - bar_px
    cv2.line(image, (round(left), 18), (round(right), 18), _INK, 2)
    for u in (left, right):
        cv2.line(image, (round(u), 12), (round(u), 24), _INK, 2)
    _text(image, "1 m", (left - 38, 24), _INK, 0.5, 1)
    _text(image, _fitted(state or "-", left - 60 - 150, 0.6, 2), (150, 24), _INK, 0.6, 2)
    _text(image, scene.world_name, (10, view.height_px - 4), _PLATE, 0.45, 1)


def render(scene: Scene, state: str, t: float, view: View) -> Image:
    """The frame of ``scene`` (BGR, ``view.height_px`` x ``view.width_px``): the world, the
    vehicle and arm, the state name and the mission time ``t`` in a band at the top."""
    image = np.empty((view.height_px, view.width_px, 3), dtype=np.uint8)
    image[:] = _SKY
    _draw_static(image, view, scene)
    _draw_packages(image, view, scene)
    if scene.payload is not None:
        _poly(image, view, scene.payload, _PAYLOAD, _INK)
    _draw_vehicle(image, view, scene)
    _draw_overlay(image, view, scene, state, t)
    return image


# ---------------------------------------------------------------------- recording
class VideoRecorder:
    """Writes the run on ``adapter`` to ``path`` as the runner ticks: call it as ``on_tick``
    (``(t, state, signals)``), then :meth:`close`. Frame ``k`` shows the first tick at or
    after ``k / fps``; a tick that covers several frame times (a mission rate below ``fps``)
    repeats its frame. ``TypeError`` for an adapter that is not the ``sim`` adapter (see
    :func:`~missionlang.viz.scene.capturable`), ``OSError`` when the file cannot be opened
    for writing."""

    def __init__(self, path: Path, adapter: Adapter, *, fps: float = DEFAULT_FPS,
                 size_px: tuple[int, int] = DEFAULT_SIZE_PX) -> None:
        if not isinstance(adapter, SimAdapter):
            raise TypeError(f"a video needs the sim adapter, not {type(adapter).__name__}")
        if not (math.isfinite(fps) and fps > 0.0):
            raise ValueError(f"fps must be positive, got {fps!r}")
        self.path = path
        self.adapter = adapter
        self.fps = float(fps)
        self.view = View.fit(capture(adapter).bounds_m, size_px)
        fourcc = cv2.VideoWriter.fourcc(*video_codec(path))
        self._writer = cv2.VideoWriter(str(path), fourcc, self.fps, size_px)
        if not self._writer.isOpened():
            raise OSError(f"cannot open {path} for writing a video")
        self.frames = 0

    def __call__(self, t: float, state: str, signals: Mapping[str, Any]) -> None:
        due = math.floor(t * self.fps + 1e-9) + 1  # frames whose time is at or before t
        if due <= self.frames:
            return
        image = render(capture(self.adapter), state, t, self.view)
        while self.frames < due:
            self._writer.write(image)
            self.frames += 1

    @property
    def duration_s(self) -> float:
        """The video's length: frames / fps."""
        return self.frames / self.fps

    def close(self) -> None:
        self._writer.release()
