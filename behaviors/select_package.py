"""``select_package``: choose the closest visible package that is not yet placed.

The mission's place groups (``groups``: each a destination slot's marker id and the package
marker ids that go there) say which markers are packages: only those are ever selected, so a
destination (shelf-slot) marker never is, whatever its distance (the original's Closest
strategy did not tell them apart, aa §10.9). The behavior looks at ``camera.detections`` for
``look`` seconds (the latest record of each marker over those frames, so a marker that drops
out of one frame is not passed over for a farther one) and, among the package markers within
``max_distance`` of the camera that are not placed, takes the closest; it publishes its id
(``target.id``), its destination (``target.destination``) and its position (``target.x``,
``target.y``, ``target.z``) and ends with ``selected``. It keeps looking (every marker seen
since the start counts, at its latest record) until one is found.

**Placed.** A package is placed when its marker is seen within ``placed_radius`` of its own
destination's marker (both at their latest records). A slot's marker sits on a label plate
8 cm above the shelf board, facing -x, so a package standing on that slot has its top-face
marker a few centimetres from it: 0.15 m tells "on its slot" from "anywhere else" (the table,
another slot, in the gripper in front of the shelf). A package whose destination marker has
not been seen counts as not placed.

While it looks, the vehicle holds where it was (the flight behaviors' hold). ``none_visible``
when no selectable package has been seen by ``timeout`` (at the earliest after ``look``).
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
    OBSERVED_READS,
    ReferenceFlight,
    controller_param,
    flight_publishes,
    position,
    prepare_flight,
    reference_to,
)

_SOURCE = "behavior:select_package"
_GROUPS_EXAMPLE = [{"destination": 21, "packages": [11]},
                   {"destination": 22, "packages": [12]},
                   {"destination": 23, "packages": [13]}]


def _marker_id(doc: str) -> dict[str, Any]:
    return {"description": doc, "type": "integer", "minimum": 0, "maximum": 1023}


class SelectPackage(Behavior):
    """Publish the closest visible package not yet placed; ``selected``, ``none_visible``."""

    name = "select_package"
    summary = ("Choose the closest visible package marker not yet placed (never a destination "
               "marker); publish target.id, target.destination and its position.")
    params_schema = params_object({
        "groups": {
            "description": "The place groups: each destination slot's marker id and the "
                           "package marker ids that go there",
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["destination", "packages"],
                "properties": {
                    "destination": _marker_id("The destination slot's marker id"),
                    "packages": {"description": "The marker ids of the packages that go there",
                                 "type": "array", "minItems": 1, "uniqueItems": True,
                                 "items": _marker_id("A package's marker id")},
                },
            },
            "examples": [_GROUPS_EXAMPLE],
        },
        "placed_radius": quantity_param(
            "m", "A package seen this close to its destination's marker counts as placed",
            default=0.15, exclusive_minimum=0.0, maximum=2.0),
        "max_distance": quantity_param(
            "m", "Only packages at most this far from the camera are selected", default=3.0,
            exclusive_minimum=0.0, maximum=50.0),
        "look": quantity_param(
            "s", "How long to look before choosing: the markers of every camera frame in that "
            "time count (the latest record of each), so a marker that drops out of one frame "
            "is not passed over for a farther one", default=0.3, minimum=0.0, maximum=60.0),
        "timeout": quantity_param(
            "s", "How long to look for a selectable package before 'none_visible'",
            default=2.0, minimum=0.0, maximum=600.0),
        "controller": controller_param(),
    }, required=["groups"])
    success_outcomes = ("selected",)
    failure_outcomes = ("none_visible",)
    reads = (*FLIGHT_READS, *OBSERVED_READS, "camera.detections")
    publishes = (
        SignalSpec("target.id", SignalType.INT, "", "the selected package's marker id",
                   source=_SOURCE),
        SignalSpec("target.destination", SignalType.INT, "",
                   "the marker id of the selected package's destination slot", source=_SOURCE),
        SignalSpec("target.x", SignalType.FLOAT, "m", "the selected package's marker, x",
                   source=_SOURCE),
        SignalSpec("target.y", SignalType.FLOAT, "m", "the selected package's marker, y",
                   source=_SOURCE),
        SignalSpec("target.z", SignalType.FLOAT, "m", "the selected package's marker, z",
                   source=_SOURCE),
        *flight_publishes("select_package"),
    )
    can_block = False
    needs = {"marker": "none_visible", "sdk_mode": None}

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load the flight's modules (and the MPC's, for controller: mpc) before a tick."""
        prepare_flight(params)

    def __init__(self) -> None:
        self._flight = ReferenceFlight(observe=True)
        self._destination: dict[int, int] = {}
        self._params: Mapping[str, Any] = {}
        self._look_s = 0.0
        self._until_s = 0.0
        self._seen: dict[int, Mapping[str, Any]] = {}

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._params = params
        self._destination = destinations(params["groups"])
        self._look_s = t + float(params["look"])
        self._until_s = max(self._look_s, t + float(params["timeout"]))
        self._seen = {}
        here = position(ctx.signals)
        yaw = float(ctx.signals["pose.yaw"])
        self._flight = ReferenceFlight(observe=True)
        self._flight.begin(t, reference_to(here, yaw, here, yaw, 0.3, 0.1),
                           str(params["controller"]), ctx.signals)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        commands = self._flight.command(t, ctx.signals)
        signals = self._flight.estimates()
        for record in ctx.signals.get("camera.detections") or ():
            self._seen[int(record["id"])] = record
        chosen = None
        if t >= self._look_s - 1e-9:
            chosen = select(tuple(self._seen.values()), self._destination,
                            float(self._params["placed_radius"]),
                            float(self._params["max_distance"]))
        if chosen is not None:
            signals.update({
                "target.id": int(chosen["id"]),
                "target.destination": self._destination[int(chosen["id"])],
                "target.x": float(chosen["x"]), "target.y": float(chosen["y"]),
                "target.z": float(chosen["z"])})
            return StepResult("selected", commands, signals)
        status: Status | str = "none_visible" if t >= self._until_s else Status.RUNNING
        return StepResult(status, commands, signals)


def destinations(groups: Any) -> dict[int, int]:
    """Package marker id -> destination marker id; ValueError for a package in two groups or
    a marker that is both a package and a destination."""
    out: dict[int, int] = {}
    slots = {int(g["destination"]) for g in groups}
    for group in groups:
        destination = int(group["destination"])
        for package in group["packages"]:
            package = int(package)
            if package in out and out[package] != destination:
                raise ValueError(f"package marker {package} is in two place groups "
                                 f"(destinations {out[package]} and {destination})")
            if package in slots:
                raise ValueError(f"marker {package} is both a package and a destination")
            out[package] = destination
    return out


def select(detections: Any, destination: Mapping[int, int], placed_radius_m: float,
           max_distance_m: float) -> Mapping[str, Any] | None:
    """The closest package record of ``detections`` that is not placed (see the module's
    docstring), or None."""
    seen = {int(d["id"]): d for d in detections}
    best: Mapping[str, Any] | None = None
    for marker_id, record in seen.items():
        if marker_id not in destination or float(record["distance"]) > max_distance_m:
            continue
        slot = seen.get(destination[marker_id])
        if slot is not None and math.dist(
                (float(record["x"]), float(record["y"]), float(record["z"])),
                (float(slot["x"]), float(slot["y"]), float(slot["z"]))) <= placed_radius_m:
            continue
        if best is None or float(record["distance"]) < float(best["distance"]):
            best = record
    return best
