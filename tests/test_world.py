"""World files: the shipped worlds load and name their schema, sampling is deterministic per
seed, every kind of bad world gets its diagnostic at the right line and column, and
``missionlang validate`` and check-jsonschema agree."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app
from missionlang.diagnostics import Diagnostic, MissionError
from missionlang.sim.world import World, check_world, is_world_file, load_world

REPO = Path(__file__).resolve().parent.parent
WORLDS = sorted((REPO / "missions" / "worlds").glob("*.yaml"))
SCHEMA = REPO / "schemas" / "world.schema.json"

BASE = """\
world: 1
name: t
vehicle:
  mass: 3 kg
  inertia: 0.09 kg*m^2
  arm: {link_lengths: [30 cm, 25 cm]}
start: {x: 0 m, z: 1 m}
table: {x: 1 m, height: 75 cm, length: 1 m}
packages:
  - name: a
    marker_id: 1
    mass: 150 g
    x: 1 m
    destination: 5
    mating_plate: {width: 5 cm}
shelf:
  slots:
    - {marker_id: 5, x: 3 m, z: 1 m, width: 20 cm}
"""


def _world(tmp_path: Path, replace: dict[int, str] | None = None, extra: str = "") -> Path:
    lines = BASE.splitlines()
    for number, text in (replace or {}).items():
        lines[number - 1] = text
    path = tmp_path / "w.yaml"
    path.write_text("\n".join(lines) + "\n" + extra, encoding="utf-8")
    return path


def _problems(path: Path) -> list[Diagnostic]:
    world, problems = check_world(path)
    assert world is None and problems
    return problems


# ---------------------------------------------------------------------------------- shipped
def test_there_are_worlds() -> None:
    assert {p.name for p in WORLDS} >= {"table_shelf.yaml", "wall_sensor.yaml"}


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.name)
def test_shipped_world_loads_and_names_its_schema(path: Path) -> None:
    assert is_world_file(path)
    world = load_world(path, seed=0)
    assert isinstance(world, World)
    assert world.vehicle.mass_kg > 0 and world.vehicle.inertia_kg_m2 > 0
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first == "# yaml-language-server: $schema=../../schemas/world.schema.json"


def test_table_shelf_is_the_papers_pick_and_place() -> None:
    world = load_world(REPO / "missions" / "worlds" / "table_shelf.yaml", seed=7)
    assert world.table is not None and world.shelf is not None
    assert 3 <= len(world.packages) <= 4
    slot_ids = {s.marker_id for s in world.shelf.slots}
    for pkg in world.packages:
        assert 0.120 <= pkg.mass_kg <= 0.170
        assert pkg.destination in slot_ids
        assert world.shelf.slot(pkg.destination).marker_id == pkg.destination
        assert world.table.left_m <= pkg.x_m - pkg.length_m / 2
        assert pkg.x_m + pkg.length_m / 2 <= world.table.right_m
        assert 0 < pkg.mating_plate.width_m <= pkg.length_m
    with pytest.raises(KeyError):
        world.shelf.slot(99)
    assert world.vehicle.arm.link_lengths_m == (0.30, 0.25)
    assert world.vehicle.gripper.tolerance_m == pytest.approx(0.02)
    assert world.faults.attach_failure_probability == pytest.approx(0.1)


def test_wall_sensor_has_roi_and_adhesive_payload() -> None:
    world = load_world(REPO / "missions" / "worlds" / "wall_sensor.yaml", seed=3)
    assert world.wall is not None
    assert world.wall.roi.z_min_m < world.wall.roi.z_max_m
    payload = world.wall.payload
    assert 3.0 <= payload.force_threshold_n <= 5.0
    assert payload.dwell_time_s == pytest.approx(0.5)
    assert world.faults.adhesion_failure_probability == payload.failure_probability == 0.05
    assert world.packages == () and world.table is None
    assert world.vehicle.gripper.hold_moment_n_m == pytest.approx(0.1)  # N*m, from "0.1 N*m"
    table = load_world(REPO / "missions" / "worlds" / "table_shelf.yaml", seed=3)
    assert table.vehicle.gripper.hold_moment_n_m == math.inf  # rigid unless said


# ---------------------------------------------------------------------------------- sampling
@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.name)
def test_same_seed_same_world(path: Path) -> None:
    assert load_world(path, seed=42) == load_world(path, seed=42)


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.name)
def test_other_seed_other_draws(path: Path) -> None:
    a, b = load_world(path, seed=1), load_world(path, seed=2)
    assert a != b
    assert a.vehicle == b.vehicle  # constants are not drawn


def test_distributions_stay_in_their_support(tmp_path: Path) -> None:
    path = _world(tmp_path, {12: "    mass: {normal: {mean: 150 g, std: 50 g, min: 120 g, "
                                 "max: 170 g}}",
                             13: "    x: {choice: [0.8 m, 1.2 m]}"},
                  extra="wind: {x: {uniform: [-1 m/s, 1 m/s]}}\n")
    masses, xs, winds = set(), set(), set()
    for seed in range(200):
        world = load_world(path, seed)
        masses.add(world.packages[0].mass_kg)
        xs.add(world.packages[0].x_m)
        winds.add(world.wind.x_m_s)
    assert min(masses) == pytest.approx(0.120) and max(masses) == pytest.approx(0.170)
    assert xs == {0.8, 1.2}
    assert all(-1 <= w <= 1 for w in winds) and len(winds) == 200


def test_units_are_converted_to_si(tmp_path: Path) -> None:
    world = load_world(_world(tmp_path, {7: "start: {x: 20 cm, z: 1 m, pitch: 0.5 deg}"}))
    assert world.start.x_m == pytest.approx(0.2)
    assert world.start.pitch_rad == pytest.approx(0.5 * 3.141592653589793 / 180)
    assert world.packages[0].mass_kg == pytest.approx(0.15)
    assert world.vehicle.arm.mount_z_m == pytest.approx(-0.10)  # a default


# ---------------------------------------------------------------------------------- bad worlds
BAD = [
    pytest.param({12: "    mass: 150 g\n    colour: red"}, "ML201", 13, 5, "unknown key 'colour'",
                 id="unknown-key"),
    pytest.param({12: "    mass: 150 cm"}, "ML306", 12, 11, "expected a mass", id="wrong-unit"),
    pytest.param({12: "    mass: -150 g"}, "ML500", 12, 11, "must be positive",
                 id="negative-mass"),
    pytest.param({12: "    mass: {normal: {mean: 150 g, std: 50 g}}"}, "ML500", 12, 11,
                 "no lower bound", id="unclipped-normal-mass"),
    pytest.param({12: "    mass: {uniform: [-10 g, 120 g]}"}, "ML500", 12, 11,
                 "uniform distribution goes down to -0.01 kg", id="uniform-negative-mass"),
    pytest.param({12: "    mass: {uniform: [170 g, 120 g]}"}, "ML501", 12, 21, "lo <= hi",
                 id="uniform-lo-above-hi"),
    pytest.param({12: "    mass: {normal: {mean: 150 g, std: -1 g, min: 1 g}}"}, "ML501", 12,
                 39, "std >= 0", id="negative-std"),
    pytest.param({12: "    mass: {uniform: 1}"}, "ML203", 12, 11, "a distribution",
                 id="malformed-distribution"),
    pytest.param({14: "    destination: 1", 18: "    - {marker_id: 1, x: 3 m, z: 1 m, "
                  "width: 20 cm}"}, "ML502", 11, 16, "marker id 1 is used twice",
                 id="duplicate-marker"),
    pytest.param({13: "    x: 1.48 m"}, "ML503", 13, 8, "off the table", id="package-off-table"),
    pytest.param({13: "    x: {uniform: [0.6 m, 1.46 m]}"}, "ML503", 13, 8, "off the table",
                 id="package-may-fall-off-table"),
    pytest.param({15: "    mating_plate: {width: 15 cm}"}, "ML503", 15, 27, "wider than",
                 id="plate-wider-than-package"),
    pytest.param({14: "    destination: 6"}, "ML504", 14, 18, "no shelf slot",
                 id="unknown-destination"),
    pytest.param({6: "  arm: {link_lengths: [30 cm, 25 cm]}\n  gripper: {tolerance: 4 cm}"},
                 "ML500", 7, 24, "at most 0.03", id="tolerance-above-3cm"),
    pytest.param({1: "world: 2"}, "ML203", 1, 8, "expected 1", id="wrong-version"),
]


@pytest.mark.parametrize(("replace", "code", "line", "column", "text"), BAD)
def test_bad_world_diagnostic(tmp_path: Path, replace: dict[int, str], code: str, line: int,
                              column: int, text: str) -> None:
    problems = _problems(_world(tmp_path, replace))
    assert [(d.code, d.line, d.column) for d in problems] == [(code, line, column)], problems
    assert text in problems[0].message
    assert problems[0].file.endswith("w.yaml")


def test_probability_above_one(tmp_path: Path) -> None:
    path = _world(tmp_path, extra="faults:\n  attach_failure_probability: 1.5\n")
    (d,) = _problems(path)
    assert (d.code, d.line, d.column) == ("ML500", 20, 31)


def test_roi_upside_down(tmp_path: Path) -> None:
    path = _world(tmp_path, extra="wall:\n  x: 3 m\n  roi: {z_min: 2 m, z_max: 1 m}\n"
                  "  payload: {mass: 90 g, force_threshold: 3 N, dwell_time: 0.5 s}\n")
    (d,) = _problems(path)
    assert (d.code, d.line) == ("ML503", 21)


def test_load_world_raises_with_every_problem(tmp_path: Path) -> None:
    path = _world(tmp_path, {12: "    mass: -1 g", 14: "    destination: 6"})
    with pytest.raises(MissionError) as info:
        load_world(path)
    assert [d.code for d in info.value.diagnostics] == ["ML500", "ML504"]


# ---------------------------------------------------------------------------------- the CLI
def test_validate_missions_folder_is_clean(runner: CliRunner) -> None:
    result = runner.invoke(app, ["validate", str(REPO / "missions")])
    assert result.exit_code == 0, result.output


def test_validate_reports_a_bad_world(runner: CliRunner, tmp_path: Path) -> None:
    path = _world(tmp_path, {12: "    mass: -150 g"})
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 1, result.output
    assert f"{path}:12:11" in result.output
    assert "ML500" in result.output


def test_a_mission_naming_its_world_is_a_mission(runner: CliRunner, tmp_path: Path) -> None:
    mission = tmp_path / "m.yaml"
    mission.write_text("missionlang: 1\nname: m\nworld: w.yaml\ninitial: done\nstates:\n"
                       "  done: {final: success}\n", encoding="utf-8")
    _world(tmp_path)
    assert not is_world_file(mission)
    result = runner.invoke(app, ["validate", str(mission)])
    assert result.exit_code == 0, result.output


def test_validate_good_world_and_mission_together(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(_world(tmp_path)),
                                 str(REPO / "missions" / "preflight.yaml")])
    assert result.exit_code == 0, result.output
    assert "2 files valid" in result.output


# ------------------------------------------------------------------------ check-jsonschema
def _check_jsonschema() -> list[str]:
    exe = shutil.which("check-jsonschema", path=str(Path(sys.executable).parent))
    exe = exe or shutil.which("check-jsonschema")
    assert exe, "check-jsonschema is a test dependency (pip install '.[test]')"
    return [exe]


def test_check_jsonschema_accepts_every_world() -> None:
    cmd = [*_check_jsonschema(), "--schemafile", str(SCHEMA), *map(str, WORLDS)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_check_jsonschema_rejects_a_broken_world(tmp_path: Path) -> None:
    bad = _world(tmp_path, {12: "    mass: 150 g\n    colour: red"})
    cmd = [*_check_jsonschema(), "--schemafile", str(SCHEMA), str(bad)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stdout + proc.stderr
