"""Nothing imports a module inside a tick: each shipped mission runs in the sim, in a fresh
interpreter process, and any module first imported after the first tick fails the test (an
import inside the tick path stalls a real-time run: the MPC's scipy took 0.23-0.35 s, about 17
control periods, on the first flying tick). Behaviors load what they need in prepare()."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
RUNNABLE = sorted(p for p in (REPO / "missions").glob("*.yaml"))

# Runs one mission and prints the modules imported after its first tick, as JSON.
PROBE = r"""
import importlib.abc, json, sys
from pathlib import Path
from missionlang.adapters.sim import SimAdapter
from missionlang.compiler import compile_file
from missionlang.runner import ScheduledEvent, run_mission

late = []
class Watch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        late.append(name)
        return None  # only watching: the real finders import it

path = Path(sys.argv[1])
mission = compile_file(path).mission
world = Path(mission.world) if mission.world else None
adapter = SimAdapter(seed=0, world=world, rate_hz=mission.rate_hz)
ticks = []
def on_tick(t, state, signals):
    if not ticks:
        sys.meta_path.insert(0, Watch())
    ticks.append(t)
script = [ScheduledEvent(5.0, "go")] if path.name == "preflight.yaml" else []
summary = run_mission(mission, adapter, events_script=script, until_s=400.0, on_tick=on_tick)
print(json.dumps({"late": sorted(set(late)), "ticks": len(ticks),
                  "outcome": summary.outcome.value}))
"""


def test_there_are_missions_to_watch() -> None:
    assert len(RUNNABLE) >= 7


@pytest.mark.slow
@pytest.mark.parametrize("path", RUNNABLE, ids=lambda p: p.stem)
def test_no_module_is_imported_after_the_first_tick(path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True,
                          text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["ticks"] > 100
    assert report["late"] == [], f"imported inside a tick: {report['late']}"


def test_the_watch_sees_a_late_import(tmp_path: Path) -> None:
    """The probe's watch is not blind: a behavior that imports in step() is caught."""
    probe = PROBE.replace("late = []", "late = []\nimport importlib").replace(
        "    ticks.append(t)", "    ticks.append(t)\n    if len(ticks) == 3:\n"
        "        import colorsys  # stands for an import in the tick path")
    proc = subprocess.run([sys.executable, "-c", probe, str(REPO / "missions" /
                           "hover_land.yaml")], capture_output=True, text=True, timeout=600,
                          cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "colorsys" in json.loads(proc.stdout.strip().splitlines()[-1])["late"]
