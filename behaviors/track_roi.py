"""``track_roi``: fit the region of interest's plane and publish its surface frame.

The paper's ROI stereo tracking (section VII-A): the least-squares plane of the depth sensor's
point cloud of the region (``depth.points``, in the mission frame;
:func:`missionlang.sim.depth.fit_plane`, the smallest singular vector of the centred points),
its normal oriented towards the vehicle. A fit counts when it has enough points and an RMS
residual below ``max_residual``. The behavior averages ``frames`` such fits (one per depth
frame) and publishes the surface frame: the region's centroid (``roi.x``, ``roi.y``,
``roi.z``), its unit normal towards the vehicle (``roi.normal_x``, ``roi.normal_y``,
``roi.normal_z``), the vehicle's distance from the plane (``roi.distance``) and the fit's
residual (``roi.residual``), then ends with ``tracked``. ``press``, ``check_adhesion`` and
``retreat`` push, pull and back off along that normal; ``visual_servo`` with
``frame: surface`` servos relative to it. ``lost`` when no good fit came within ``timeout``.
The vehicle holds where it was meanwhile.
"""

from __future__ import annotations

import math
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
from missionlang.signals import SignalSpec, SignalType
from missionlang_behaviors._flight import (
    FLIGHT_READS,
    ReferenceFlight,
    controller_param,
    flight_publishes,
    position,
    prepare_flight,
    reference_to,
)
from missionlang_behaviors._manipulation import Plane, fit_surface, same_cloud

_SOURCE = "behavior:track_roi"
_FIELDS = {
    "roi.x": ("m", "the region of interest's centroid, x"),
    "roi.y": ("m", "the region of interest's centroid, y"),
    "roi.z": ("m", "the region of interest's centroid, z"),
    "roi.normal_x": ("", "the region's unit normal (towards the vehicle), x"),
    "roi.normal_y": ("", "the region's unit normal (towards the vehicle), y"),
    "roi.normal_z": ("", "the region's unit normal (towards the vehicle), z"),
    "roi.distance": ("m", "the vehicle's distance from the region's plane"),
    "roi.residual": ("m", "RMS orthogonal residual of the plane fit"),
}


class TrackRoi(Behavior):
    """Fit the region's plane from ``depth.points``; publish ``roi.*``; ``tracked``, ``lost``."""

    name = "track_roi"
    summary = ("Least-squares plane fit of the depth sensor's region of interest; publish "
               "its centroid and normal (roi.*); 'tracked', 'lost'.")
    params_schema = params_object({
        "frames": {"description": "How many good depth frames to average", "type": "integer",
                   "minimum": 1, "maximum": 50, "default": 3},
        "max_residual": quantity_param("m", "A fit with a larger RMS residual is rejected",
                                       default=0.02, exclusive_minimum=0.0, maximum=1.0),
        "timeout": quantity_param("s", "How long to wait for the fits before 'lost'",
                                  default=3.0, exclusive_minimum=0.0, maximum=600.0),
        "controller": controller_param(),
    })
    success_outcomes = ("tracked",)
    failure_outcomes = ("lost",)
    reads = (*FLIGHT_READS, "depth.points")
    publishes = (*(SignalSpec(name, SignalType.FLOAT, unit, doc, source=_SOURCE)
                   for name, (unit, doc) in _FIELDS.items()),
                 *flight_publishes("track_roi"))
    can_block = False
    needs = {"depth": "lost", "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight()
        self._fits: list[Plane] = []
        self._last: Any = None
        self._params: Mapping[str, Any] = {}
        self._until_s = 0.0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        self._fits = []
        self._last = None
        self._until_s = t + float(params["timeout"])
        here = position(ctx.signals)
        yaw = float(ctx.signals["pose.yaw"])
        self._flight = ReferenceFlight()
        self._flight.begin(t, reference_to(here, yaw, here, yaw, 0.3, 0.1),
                           str(params["controller"]), ctx.signals)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        signals = ctx.signals
        commands = self._flight.command(t, signals)
        published = self._flight.estimates()
        cloud = signals.get("depth.points") or ()
        if cloud and not same_cloud(cloud, self._last):
            self._last = cloud
            plane = fit_surface(cloud, position(signals), float(self._params["max_residual"]))
            if plane is not None:
                self._fits.append(plane)
        if len(self._fits) >= int(self._params["frames"]):
            published.update(surface_signals(self._fits))
            return StepResult("tracked", commands, published)
        status: Status | str = "lost" if t >= self._until_s else Status.RUNNING
        return StepResult(status, commands, published)


def surface_signals(fits: list[Plane]) -> dict[str, float]:
    """The ``roi.*`` values of the average of ``fits``."""
    n = len(fits)
    c = [sum(f.centroid[i] for f in fits) / n for i in range(3)]
    m = [sum(f.normal[i] for f in fits) / n for i in range(3)]
    norm = math.sqrt(sum(v * v for v in m)) or 1.0
    return {
        "roi.x": c[0], "roi.y": c[1], "roi.z": c[2],
        "roi.normal_x": m[0] / norm, "roi.normal_y": m[1] / norm, "roi.normal_z": m[2] / norm,
        "roi.distance": sum(f.distance_m for f in fits) / n,
        "roi.residual": sum(f.residual_m for f in fits) / n,
    }
