"""Every mission in missions/ is a fixture: it validates, names its schema, and a plain JSON
Schema validator (check-jsonschema) accepts it too. World files (a top-level 'world' key and no
'missionlang', as ``missionlang validate`` tells them apart) are checked in tests/test_world.py."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from missionlang.compiler import compile_file
from missionlang.sim.world import is_world_file

REPO = Path(__file__).resolve().parent.parent
MISSIONS = sorted(p for p in (REPO / "missions").rglob("*.yaml") if not is_world_file(p))


def _id(p: Path) -> str:
    return str(p.relative_to(REPO / "missions"))


def test_there_are_missions() -> None:
    assert MISSIONS


@pytest.mark.parametrize("path", MISSIONS, ids=_id)
def test_mission_compiles(path: Path) -> None:
    result = compile_file(path)
    assert result.ok, "\n".join(d.message for d in result.diagnostics)
    assert result.mission is not None and result.mission.states


@pytest.mark.parametrize("path", MISSIONS, ids=_id)
def test_mission_names_its_schema(path: Path) -> None:
    first = path.read_text(encoding="utf-8").splitlines()[0]
    prefix = "# yaml-language-server: $schema="
    assert first.startswith(prefix)
    schema = (path.parent / first[len(prefix):]).resolve()
    assert schema == REPO / "schemas" / "mission.schema.json"


def _check_jsonschema() -> list[str]:
    exe = shutil.which("check-jsonschema", path=str(Path(sys.executable).parent))
    exe = exe or shutil.which("check-jsonschema")
    assert exe, "check-jsonschema is a test dependency (pip install '.[test]')"
    return [exe]


def test_check_jsonschema_accepts_every_mission() -> None:
    cmd = [*_check_jsonschema(), "--schemafile", str(REPO / "schemas" / "mission.schema.json"),
           *map(str, MISSIONS)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_check_jsonschema_rejects_a_broken_mission(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("missionlang: 1\nname: x\ninitial: a\nstates:\n  a:\n    transitions:\n"
                   "      - {event: go, after: 1 s, to: a}\n", encoding="utf-8")
    cmd = [*_check_jsonschema(), "--schemafile", str(REPO / "schemas" / "mission.schema.json"),
           str(bad)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1


# Every shipped mission runs to its expected end in the sim with a fixed seed (lib/ files are
# sub-missions; they run inside the missions that use them). preflight waits for an operator's
# 'go', which an events script gives it.
EXPECTED_END = {
    "hover_land.yaml": ("success", "on_ground"),
    "waypoint_tour.yaml": ("success", "on_ground"),
    "visual_servo.yaml": ("success", "on_ground"),
    "pick_place.yaml": ("success", "done"),
    # seed 0 places all three without a second try (seed 2 draws an attach failure, which it
    # does not retry: landed_unfinished); the campaign measures how often it fails
    "pick_place_no_recovery.yaml": ("success", "done"),
    "preflight.yaml": ("success", "ready"),
    "sensor_place.yaml": ("success", "done"),
}
RUNNABLE = [p for p in MISSIONS if p.parent.name != "lib"]


def test_every_runnable_mission_has_an_expected_end() -> None:
    assert sorted(p.name for p in RUNNABLE) == sorted(EXPECTED_END)


@pytest.mark.parametrize("path", RUNNABLE, ids=_id)
def test_mission_runs_to_its_expected_end_in_the_sim(path: Path, tmp_path: Path) -> None:
    from missionlang.adapters.sim import SimAdapter
    from missionlang.runner import ScheduledEvent, run_mission

    mission = compile_file(path).mission
    assert mission is not None
    script = [ScheduledEvent(5.0, "go")] if path.name == "preflight.yaml" else []
    world = Path(mission.world) if mission.world else None
    adapter = SimAdapter(seed=0, world=world, rate_hz=mission.rate_hz)
    summary = run_mission(mission, adapter, events_script=script, until_s=400.0)
    assert (summary.outcome.value, summary.final_state) == EXPECTED_END[path.name], \
        [(t["t"], t["from"], t["to"]) for t in summary.transitions]
    assert not summary.faults
    if path.name == "sensor_place.yaml":  # the sensor stays on the wall after the release
        assert adapter.adhesive is not None and adapter.adhesive.stuck
        assert not adapter.gripper.attached
    if path.name == "pick_place.yaml":  # every package on its slot's board
        shelf = adapter.world_model.shelf
        assert shelf is not None
        for package, body in zip(adapter.world_model.packages, adapter.package_bodies,
                                 strict=True):
            slot = shelf.slot(package.destination)
            assert abs(body.position.x - slot.x_m) < slot.width_m / 2
            assert body.position.y == pytest.approx(slot.z_m + package.height_m / 2, abs=0.01)
