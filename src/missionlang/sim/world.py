"""Simulation worlds: the YAML world file, its checks, and sampling it into a typed World.

Owns schemas/world.schema.json (loading it, checking a file against it with line and column),
the meaning of every world value (units converted to SI, ranges such as "a mass is positive",
distributions such as ``{uniform: [lo, hi]}``), the cross-checks (unique marker ids, packages on
the table, destinations that name a shelf slot), and ``load_world(path, seed)``, which draws every
distribution from ``random.Random(seed)`` in document order: the same file and seed give an
identical, frozen :class:`World`.

Imports only the standard library and missionlang's loader, schema, units and diagnostics: it is
used by ``missionlang validate``, which must stay light. It must not import numpy, pymunk, cv2 or
any other part of the simulation; they build their bodies from the World this module returns.
"""

from __future__ import annotations

import json
import math
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from missionlang.diagnostics import Diagnostic, JsonPath, MissionError
from missionlang.loader import SourceMap, load_file
from missionlang.schema import load_schema, validate_against
from missionlang.units import (
    ANGLE,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    MASS,
    TIME,
    TORQUE,
    VELOCITY,
    Dim,
    UnitError,
    convert,
    describe,
)

WORLD_SCHEMA_FILE = "world.schema.json"
WORLD_KEY = "world"
MISSION_KEY = "missionlang"
INERTIA = MASS * LENGTH ** 2
MAX_GRIPPER_TOLERANCE_M = 0.03  # the paper's mating plate: <= 3 cm of position error

# World-file diagnostic codes (documented in docs/worlds.md); schema, YAML and unit problems
# use the codes missions use (ML1xx, ML2xx, ML306).
CODE_RANGE = "ML500"  # a value outside its range (negative mass, probability above 1...)
CODE_DISTRIBUTION = "ML501"  # a distribution that cannot be drawn from (lo > hi, std < 0)
CODE_DUPLICATE_MARKER = "ML502"  # two markers with one id
CODE_GEOMETRY = "ML503"  # a package off the table, a plate wider than its package...
CODE_DESTINATION = "ML504"  # a package's destination names no shelf slot

_VALUE_FORMS = ("a number, a quantity such as '150 g', or a distribution: {uniform: [lo, hi]}, "
                "{normal: {mean: ..., std: ...}} or {choice: [a, b, ...]}")


def world_schema() -> dict[str, Any]:
    return load_schema(WORLD_SCHEMA_FILE)


# ---------------------------------------------------------------------------------- the World
@dataclass(frozen=True)
class Pose:
    x_m: float
    z_m: float
    pitch_rad: float
    pad_marker_id: int | None = None


@dataclass(frozen=True)
class Arm:
    link_lengths_m: tuple[float, float]
    link_masses_kg: tuple[float, float]
    mount_x_m: float
    mount_z_m: float


@dataclass(frozen=True)
class Gripper:
    tolerance_m: float
    hold_moment_n_m: float = math.inf  # the magnet's hold against turning the plate


@dataclass(frozen=True)
class Vehicle:
    mass_kg: float
    inertia_kg_m2: float
    arm: Arm
    gripper: Gripper


@dataclass(frozen=True)
class Table:
    x_m: float
    height_m: float
    length_m: float

    @property
    def left_m(self) -> float:
        return self.x_m - self.length_m / 2

    @property
    def right_m(self) -> float:
        return self.x_m + self.length_m / 2


@dataclass(frozen=True)
class MatingPlate:
    width_m: float


@dataclass(frozen=True)
class Package:
    name: str
    marker_id: int
    mass_kg: float
    x_m: float
    length_m: float
    height_m: float
    destination: int
    mating_plate: MatingPlate


@dataclass(frozen=True)
class Slot:
    marker_id: int
    x_m: float
    z_m: float
    width_m: float


@dataclass(frozen=True)
class Shelf:
    slots: tuple[Slot, ...]

    def slot(self, marker_id: int) -> Slot:
        """The slot with this marker id (KeyError when there is none)."""
        for s in self.slots:
            if s.marker_id == marker_id:
                return s
        raise KeyError(marker_id)


@dataclass(frozen=True)
class Roi:
    z_min_m: float
    z_max_m: float


@dataclass(frozen=True)
class AdhesivePayload:
    mass_kg: float
    force_threshold_n: float
    dwell_time_s: float
    hold_force_n: float
    failure_probability: float


@dataclass(frozen=True)
class Wall:
    x_m: float
    roi: Roi
    payload: AdhesivePayload


@dataclass(frozen=True)
class Wind:
    x_m_s: float
    z_m_s: float
    gust_std_m_s: float


@dataclass(frozen=True)
class Faults:
    attach_failure_probability: float
    adhesion_failure_probability: float
    marker_loss_probability: float
    frame_drop_probability: float


@dataclass(frozen=True)
class World:
    name: str
    file: str
    seed: int
    vehicle: Vehicle
    start: Pose
    table: Table | None
    packages: tuple[Package, ...]
    shelf: Shelf | None
    wall: Wall | None
    wind: Wind
    faults: Faults


# ---------------------------------------------------------------------------------- values
@dataclass(frozen=True)
class Dist:
    """One world number in SI: a constant or a distribution, with the range it can take."""

    kind: str  # const, uniform, normal, choice
    a: float = 0.0  # const: the value; uniform: lo; normal: mean
    b: float = 0.0  # uniform: hi; normal: std
    lo: float = -math.inf  # normal: clip bounds
    hi: float = math.inf
    options: tuple[float, ...] = ()

    @property
    def support(self) -> tuple[float, float]:
        if self.kind == "const":
            return self.a, self.a
        if self.kind == "uniform":
            return self.a, self.b
        if self.kind == "choice":
            return min(self.options), max(self.options)
        if self.b == 0.0:
            v = min(max(self.a, self.lo), self.hi)
            return v, v
        return self.lo, self.hi

    def sample(self, rng: random.Random) -> float:
        if self.kind == "const":
            return self.a
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b)
        if self.kind == "choice":
            return rng.choice(self.options)
        return min(max(rng.gauss(self.a, self.b), self.lo), self.hi)


def _get(data: object, path: JsonPath) -> object:
    for part in path:
        if isinstance(data, dict) and isinstance(part, str):
            data = data.get(part)
        elif isinstance(data, list) and isinstance(part, int) and part < len(data):
            data = data[part]
        else:
            return None
    return data


class _Reader:
    """Turns world values into SI numbers, drawing distributions; collects every problem."""

    def __init__(self, data: Mapping[str, Any], source: SourceMap, rng: random.Random):
        self.data = data
        self.source = source
        self.rng = rng
        self.problems: list[Diagnostic] = []

    def problem(self, path: JsonPath, code: str, message: str, hint: str | None = None,
                key: bool = False) -> None:
        self.problems.append(self.source.diagnostic(path, code, message, hint=hint, key=key))

    def dist(self, path: JsonPath, dim: Dim, *, default: float | None = None,
             low: float | None = None, low_open: bool = False, high: float | None = None
             ) -> Dist:
        """The value at ``path`` as a Dist, checked against its dimension and its range."""
        raw = _get(self.data, path)
        if raw is None:
            assert default is not None, f"{path} is required by the schema"
            return Dist("const", default)
        d = self._parse(raw, path, dim)
        if d is None:
            return Dist("const", default if default is not None else 0.0)
        lo, hi = d.support
        name = "'" + ".".join(str(p) for p in path if isinstance(p, str))[-40:] + "'"
        unit = str(dim) if not dim.is_dimensionless() else ""
        if low is not None and (lo < low or (low_open and lo <= low)):
            relation = "positive" if low_open and low == 0 else \
                f"{'above' if low_open else 'at least'} {low:g} {unit}".rstrip()
            self.problem(path, CODE_RANGE, f"{name} must be {relation}"
                         + _got(raw, d, lo, unit, "down"),
                         hint="clip the normal distribution with 'min:'"
                         if d.kind == "normal" else None)
        elif high is not None and hi > high:
            self.problem(path, CODE_RANGE, f"{name} must be at most {high:g} {unit}".rstrip()
                         + _got(raw, d, hi, unit, "up"),
                         hint="clip the normal distribution with 'max:'"
                         if d.kind == "normal" else None)
        return d

    def num(self, path: JsonPath, dim: Dim, **kwargs: Any) -> float:
        return self.dist(path, dim, **kwargs).sample(self.rng)

    def _quantity(self, raw: object, path: JsonPath, dim: Dim) -> float | None:
        try:
            return convert(raw, dim)
        except UnitError as exc:
            expected = describe(dim, article=True, unit=True)
            self.problem(path, "ML306", f"expected {expected}, got {_show(raw)}: "
                         f"{exc.message}" if "expected" not in exc.message else exc.message,
                         hint=exc.hint)
            return None

    def _parse(self, raw: object, path: JsonPath, dim: Dim) -> Dist | None:
        if not isinstance(raw, dict):
            v = self._quantity(raw, path, dim)
            return None if v is None else Dist("const", v)
        if "uniform" in raw:
            p = (*path, "uniform")
            lo, hi = (self._quantity(v, (*p, i), dim) for i, v in enumerate(raw["uniform"]))
            if lo is None or hi is None:
                return None
            if lo > hi:
                self.problem(p, CODE_DISTRIBUTION, f"a uniform distribution needs lo <= hi, "
                             f"got [{_show(raw['uniform'][0])}, {_show(raw['uniform'][1])}]",
                             hint="write the lower bound first")
                return None
            return Dist("uniform", lo, hi)
        if "choice" in raw:
            p = (*path, "choice")
            options = [self._quantity(v, (*p, i), dim) for i, v in enumerate(raw["choice"])]
            if any(v is None for v in options):
                return None
            return Dist("choice", options=tuple(v for v in options if v is not None))
        p = (*path, "normal")
        spec = raw["normal"]
        mean = self._quantity(spec["mean"], (*p, "mean"), dim)
        std = self._quantity(spec["std"], (*p, "std"), dim)
        clip_lo = self._quantity(spec["min"], (*p, "min"), dim) if "min" in spec else -math.inf
        clip_hi = self._quantity(spec["max"], (*p, "max"), dim) if "max" in spec else math.inf
        if mean is None or std is None or clip_lo is None or clip_hi is None:
            return None
        if std < 0:
            self.problem((*p, "std"), CODE_DISTRIBUTION, "a normal distribution needs std >= 0"
                         f", got {_show(spec['std'])}")
            return None
        if clip_lo > clip_hi:
            self.problem(p, CODE_DISTRIBUTION, f"a normal distribution's clip needs min <= max"
                         f", got min {_show(spec['min'])} and max {_show(spec['max'])}")
            return None
        return Dist("normal", mean, std, clip_lo, clip_hi)


def _got(raw: object, d: Dist, bound: float, unit: str, way: str) -> str:
    if d.kind == "const":
        return f", got {_show(raw)}"
    if math.isinf(bound):
        side = "lower" if way == "down" else "upper"
        return f" for every draw, but an unclipped normal distribution has no {side} bound"
    return f" for every draw, but its {d.kind} distribution goes {way} to " \
        f"{bound:g} {unit}".rstrip()


def _show(raw: object) -> str:
    if isinstance(raw, str):
        return f"'{raw}'"
    if isinstance(raw, float | int) and not isinstance(raw, bool):
        return f"{raw:g}"
    return json.dumps(raw)


# ---------------------------------------------------------------------------------- building
def _build(r: _Reader, file: str, seed: int) -> World:
    data = r.data
    vehicle = Vehicle(
        mass_kg=r.num(("vehicle", "mass"), MASS, low=0, low_open=True),
        inertia_kg_m2=r.num(("vehicle", "inertia"), INERTIA, low=0, low_open=True),
        arm=Arm(
            link_lengths_m=(r.num(("vehicle", "arm", "link_lengths", 0), LENGTH, low=0,
                                  low_open=True),
                            r.num(("vehicle", "arm", "link_lengths", 1), LENGTH, low=0,
                                  low_open=True)),
            link_masses_kg=(r.num(("vehicle", "arm", "link_masses", 0), MASS, default=0.04,
                                  low=0, low_open=True),
                            r.num(("vehicle", "arm", "link_masses", 1), MASS, default=0.03,
                                  low=0, low_open=True)),
            mount_x_m=r.num(("vehicle", "arm", "mount", "x"), LENGTH, default=0.0),
            mount_z_m=r.num(("vehicle", "arm", "mount", "z"), LENGTH, default=-0.10),
        ),
        gripper=Gripper(tolerance_m=r.num(("vehicle", "gripper", "tolerance"), LENGTH,
                                          default=0.02, low=0, low_open=True,
                                          high=MAX_GRIPPER_TOLERANCE_M),
                        hold_moment_n_m=r.num(("vehicle", "gripper", "hold_moment"), TORQUE,
                                              default=math.inf, low=0, low_open=True)),
    )
    start = Pose(r.num(("start", "x"), LENGTH), r.num(("start", "z"), LENGTH, low=0),
                 r.num(("start", "pitch"), ANGLE, default=0.0),
                 data["start"].get("pad_marker_id"))
    table = None
    table_range: tuple[Dist, Dist] | None = None
    if "table" in data:
        tx = r.dist(("table", "x"), LENGTH)
        tlen = r.dist(("table", "length"), LENGTH, low=0, low_open=True)
        table_range = (tx, tlen)
        table = Table(tx.sample(r.rng), r.num(("table", "height"), LENGTH, low=0,
                                               low_open=True), tlen.sample(r.rng))
    markers: dict[int, JsonPath] = {}
    if start.pad_marker_id is not None:
        _claim(r, markers, start.pad_marker_id, ("start", "pad_marker_id"))
    shelf = None
    if "shelf" in data:
        slots = []
        for i, raw in enumerate(data["shelf"]["slots"]):
            p: JsonPath = ("shelf", "slots", i)
            _claim(r, markers, raw["marker_id"], (*p, "marker_id"))
            slots.append(Slot(raw["marker_id"], r.num((*p, "x"), LENGTH),
                              r.num((*p, "z"), LENGTH, low=0, low_open=True),
                              r.num((*p, "width"), LENGTH, low=0, low_open=True)))
        shelf = Shelf(tuple(slots))
    destinations = {s.marker_id for s in shelf.slots} if shelf else set()
    packages = []
    for i, raw in enumerate(data.get("packages") or ()):
        p = ("packages", i)
        _claim(r, markers, raw["marker_id"], (*p, "marker_id"))
        px = r.dist((*p, "x"), LENGTH)
        plen = r.dist((*p, "length"), LENGTH, default=0.10, low=0, low_open=True)
        plate = r.dist((*p, "mating_plate", "width"), LENGTH, low=0, low_open=True)
        if table_range is None:
            r.problem((*p, "x"), CODE_GEOMETRY, f"package '{raw['name']}' has no table to lie "
                      "on", hint="add a 'table:' with x, height and length")
        else:
            _check_on_table(r, raw["name"], p, px, plen, *table_range)
        if plate.support[1] > plen.support[0]:
            r.problem((*p, "mating_plate", "width"), CODE_GEOMETRY, f"package '{raw['name']}'"
                      "'s mating plate can be wider than the package", hint="the plate sits "
                      "on top of the package: make it at most the package's length")
        if raw["destination"] not in destinations:
            known = ", ".join(str(d) for d in sorted(destinations)) or "none"
            r.problem((*p, "destination"), CODE_DESTINATION, f"package '{raw['name']}' goes to "
                      f"marker {raw['destination']}, but no shelf slot has that marker",
                      hint=f"shelf slot markers: {known}")
        packages.append(Package(
            name=raw["name"], marker_id=raw["marker_id"],
            mass_kg=r.num((*p, "mass"), MASS, low=0, low_open=True),
            x_m=px.sample(r.rng), length_m=plen.sample(r.rng),
            height_m=r.num((*p, "height"), LENGTH, default=0.08, low=0, low_open=True),
            destination=raw["destination"], mating_plate=MatingPlate(plate.sample(r.rng))))
    names: dict[str, int] = {}
    for i, raw in enumerate(data.get("packages") or ()):
        if raw["name"] in names:
            r.problem(("packages", i, "name"), CODE_DUPLICATE_MARKER, f"two packages are named "
                      f"'{raw['name']}' (the other is package {names[raw['name']] + 1})")
        names.setdefault(raw["name"], i)
    wall = None
    if "wall" in data:
        zmin = r.dist(("wall", "roi", "z_min"), LENGTH, low=0)
        zmax = r.dist(("wall", "roi", "z_max"), LENGTH, low=0)
        if zmax.support[0] <= zmin.support[1]:
            r.problem(("wall", "roi", "z_max"), CODE_GEOMETRY, "the region of interest's z_max "
                      "must be above its z_min for every draw")
        pay: JsonPath = ("wall", "payload")
        wall = Wall(
            x_m=r.num(("wall", "x"), LENGTH),
            roi=Roi(zmin.sample(r.rng), zmax.sample(r.rng)),
            payload=AdhesivePayload(
                mass_kg=r.num((*pay, "mass"), MASS, low=0, low_open=True),
                force_threshold_n=r.num((*pay, "force_threshold"), FORCE, low=0,
                                        low_open=True),
                dwell_time_s=r.num((*pay, "dwell_time"), TIME, low=0, low_open=True),
                hold_force_n=r.num((*pay, "hold_force"), FORCE, default=20.0, low=0,
                                   low_open=True),
                failure_probability=r.num((*pay, "failure_probability"), DIMENSIONLESS,
                                          default=0.0, low=0, high=1),
            ))
    wind = Wind(r.num(("wind", "x"), VELOCITY, default=0.0),
                r.num(("wind", "z"), VELOCITY, default=0.0),
                r.num(("wind", "gust_std"), VELOCITY, default=0.0, low=0))
    f: JsonPath = ("faults",)
    faults = Faults(
        attach_failure_probability=r.num((*f, "attach_failure_probability"), DIMENSIONLESS,
                                         default=0.0, low=0, high=1),
        adhesion_failure_probability=wall.payload.failure_probability if wall else 0.0,
        marker_loss_probability=r.num((*f, "marker_loss_probability"), DIMENSIONLESS,
                                      default=0.0, low=0, high=1),
        frame_drop_probability=r.num((*f, "frame_drop_probability"), DIMENSIONLESS,
                                     default=0.0, low=0, high=1),
    )
    return World(name=data["name"], file=file, seed=seed, vehicle=vehicle, start=start,
                 table=table, packages=tuple(packages), shelf=shelf, wall=wall, wind=wind,
                 faults=faults)


def _claim(r: _Reader, markers: dict[int, JsonPath], marker_id: int, path: JsonPath) -> None:
    if marker_id in markers:
        other = markers[marker_id]
        r.problem(path, CODE_DUPLICATE_MARKER, f"marker id {marker_id} is used twice (also at "
                  f"line {r.source.mark(other).line})", hint="every package and shelf slot "
                  "needs its own marker id")
    else:
        markers[marker_id] = path


def _check_on_table(r: _Reader, name: str, path: JsonPath, px: Dist, plen: Dist, tx: Dist,
                    tlen: Dist) -> None:
    """Every draw of the package lies wholly on every draw of the table top."""
    left_worst = tx.support[1] - tlen.support[0] / 2
    right_worst = tx.support[0] + tlen.support[0] / 2
    lo = px.support[0] - plen.support[1] / 2
    hi = px.support[1] + plen.support[1] / 2
    if lo < left_worst - 1e-12 or hi > right_worst + 1e-12:
        r.problem((*path, "x"), CODE_GEOMETRY, f"package '{name}' can lie off the table: it "
                  f"spans x {lo:.3g} m to {hi:.3g} m, the table top {left_worst:.3g} m to "
                  f"{right_worst:.3g} m", hint="move the package (or narrow its distribution) "
                  "so all of it lies on the table")


# ---------------------------------------------------------------------------------- entry points
def is_world_data(data: object) -> bool:
    """A world file is a YAML mapping with the top-level key ``world`` (its version); a mission
    may name its world file with a ``world:`` key too, and so may a scenario, so a mapping that
    also has the mission's version key ``missionlang`` or the scenario's ``scenario`` is not a
    world."""
    return isinstance(data, dict) and WORLD_KEY in data and MISSION_KEY not in data \
        and "scenario" not in data


def is_world_file(path: str | Path) -> bool:
    """True when the file loads and its top-level mapping has the key ``world``."""
    loaded = load_file(Path(path))
    return loaded.ok and is_world_data(loaded.data)


def check_world(path: str | Path, seed: int = 0, display: str | None = None
                ) -> tuple[World | None, list[Diagnostic]]:
    """Load, validate and sample a world file; every problem as a diagnostic."""
    loaded = load_file(Path(path), display or str(path))
    if not loaded.ok:
        return None, loaded.diagnostics
    data, source = loaded.data, loaded.source
    problems = [_readable(d, data) for d in validate_against(world_schema(), data, source)]
    if problems:
        return None, problems
    assert isinstance(data, dict)
    reader = _Reader(data, source, random.Random(seed))
    world = _build(reader, source.file, seed)
    if reader.problems:
        return None, sorted(reader.problems, key=lambda d: (d.line, d.column, d.message))
    return world, []


def validate_world(path: str | Path, display: str | None = None) -> list[Diagnostic]:
    """The problems of a world file (none when it is valid), for ``missionlang validate``."""
    return check_world(path, 0, display)[1]


def load_world(path: str | Path, seed: int = 0) -> World:
    """The world of ``path`` with every distribution drawn from ``seed``; raises MissionError
    with every problem when the file is not a valid world."""
    world, problems = check_world(path, seed)
    if world is None:
        raise MissionError(problems)
    return world


def _readable(d: Diagnostic, data: object) -> Diagnostic:
    """jsonschema's "not valid under any of the given schemas" for a world value, in words."""
    if d.code == "ML200" and "is not valid under any of the given schemas" in d.message:
        got = _show(_get(data, d.path))
        return Diagnostic(d.file, d.line, d.column, "ML203", f"expected {_VALUE_FORMS}, got "
                          f"{got}", d.path, hint=d.hint, source_line=d.source_line)
    return d


__all__: Sequence[str] = (
    "AdhesivePayload", "Arm", "Faults", "Gripper", "MatingPlate", "Package", "Pose", "Roi",
    "Shelf", "Slot", "Table", "Vehicle", "Wall", "Wind", "World", "check_world",
    "is_world_data", "is_world_file", "load_world", "validate_world", "world_schema",
)
