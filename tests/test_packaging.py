"""What a user installs is what we test: the sdist and the wheel that ``python -m build`` makes
(the wheel built from the sdist, as a release is), their file lists, a fresh virtual
environment outside the repository that installs the wheel and runs the shipped examples, and
a third-party behavior that type-checks against the installed package (``py.typed``)."""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BEHAVIOR_MODULES = sorted(p.name for p in (REPO / "behaviors").glob("*.py"))
SCHEMAS = sorted(p.name for p in (REPO / "schemas").glob("*.json"))
WORLDS = sorted(p.name for p in (REPO / "missions" / "worlds").glob("*.yaml"))
MISSIONS = sorted(p.relative_to(REPO / "missions").as_posix()
                  for p in (REPO / "missions").rglob("*.yaml"))
SCENARIOS = sorted(p.relative_to(REPO / "scenarios").as_posix()
                   for p in (REPO / "scenarios").rglob("*.yaml"))

pytestmark = pytest.mark.slow


def _run(args: list[str], cwd: Path, timeout: float = 600, env: dict[str, str] | None = None
         ) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=env)


def _clean_env() -> dict[str, str]:
    """The environment without anything that would point Python at the repository."""
    return {k: v for k, v in os.environ.items()
            if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "MISSIONLANG_DEBUG")}


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(sdist, wheel) from ``python -m build``: the sdist from the checkout, the wheel from the
    unpacked sdist."""
    out = tmp_path_factory.mktemp("dist")
    proc = _run([sys.executable, "-m", "build", "--outdir", str(out), str(REPO)], cwd=out)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (sdist,) = out.glob("*.tar.gz")
    (wheel,) = out.glob("*.whl")
    return sdist, wheel


def test_the_wheel_holds_every_schema_world_behavior_and_example(dist: tuple[Path, Path]
                                                                  ) -> None:
    names = set(zipfile.ZipFile(dist[1]).namelist())
    assert [n for n in BEHAVIOR_MODULES if f"missionlang_behaviors/{n}" not in names] == []
    assert "missionlang_behaviors/py.typed" in names and "missionlang/py.typed" in names
    assert [n for n in SCHEMAS if f"missionlang/schemas/{n}" not in names] == []
    assert [n for n in WORLDS if f"missionlang/worlds/{n}" not in names] == []
    assert [n for n in MISSIONS if f"missionlang/examples/missions/{n}" not in names] == []
    assert [n for n in SCENARIOS if f"missionlang/examples/scenarios/{n}" not in names] == []
    assert len(BEHAVIOR_MODULES) >= 17 and len(SCHEMAS) == 3 and len(WORLDS) >= 2
    # nothing of the repository's own tooling, and no test files
    assert not any(n.startswith(("tests/", "benchmarks/", "hatch_build")) for n in names)
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(dist[1]).read(metadata).decode()
    assert "Requires-Dist: pymunk>=7" in text and "Project-URL: Source," in text
    assert "Classifier: Typing :: Typed" in text


def test_the_sdist_holds_real_files_and_no_links(dist: tuple[Path, Path]) -> None:
    with tarfile.open(dist[0]) as tar:
        members = tar.getmembers()
    assert not [m.name for m in members if m.issym() or m.islnk()]
    names = {m.name.split("/", 1)[1] for m in members if "/" in m.name}
    for folder, files in (("schemas", SCHEMAS), ("behaviors", BEHAVIOR_MODULES),
                          ("missions/worlds", WORLDS), ("scenarios", SCENARIOS)):
        assert [f for f in files if f"{folder}/{f}" not in names] == [], folder
    assert "hatch_build.py" in names and "pyproject.toml" in names


@pytest.fixture(scope="module")
def venv(dist: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment, outside the repository, with only the wheel installed."""
    root = tmp_path_factory.mktemp("fresh")
    proc = _run([sys.executable, "-m", "venv", str(root / "venv")], cwd=root)
    assert proc.returncode == 0, proc.stderr
    bindir = root / "venv" / "bin"
    proc = _run([str(bindir / "python"), "-m", "pip", "install", "--quiet",
                 "--disable-pip-version-check", str(dist[1])], cwd=root, timeout=900,
                env=_clean_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return bindir


def test_a_fresh_venv_runs_the_examples(venv: Path, tmp_path: Path) -> None:
    env = _clean_env()
    cli = str(venv / "missionlang")
    where = _run([str(venv / "python"), "-c",
                  "import missionlang, missionlang_behaviors, missionlang.resources as r; "
                  "print(missionlang.__file__); print(missionlang_behaviors.__file__); "
                  "print(r.schema_path('mission.schema.json'))"], cwd=tmp_path, env=env)
    assert where.returncode == 0, where.stderr
    for line in where.stdout.split():  # everything from the venv, nothing from the checkout
        assert Path(line).is_relative_to(venv.parent), line
    examples = tmp_path / "ex"
    copied = _run([cli, "examples", str(examples)], cwd=tmp_path, env=env)
    assert copied.returncode == 0, copied.stderr
    assert (examples / "pick_place.yaml").is_file() and (examples / "lib").is_dir()
    assert (examples / "scenarios").is_dir() and (examples / "schemas").is_dir()
    for args in (["validate", str(examples)], ["lint", str(examples)],
                 ["behaviors", "--strict"]):
        proc = _run([cli, *args], cwd=tmp_path, env=env)
        assert proc.returncode == 0, (args, proc.stdout[-3000:], proc.stderr[-3000:])
    behaviors = _run([cli, "behaviors"], cwd=tmp_path, env=env).stdout
    for name in ("takeoff", "poke_grasp", "press", "check_adhesion", "wait"):
        assert name in behaviors
    run = _run([cli, "run", str(examples / "pick_place.yaml"), "-q", "--summary-json",
                str(tmp_path / "summary.json")], cwd=tmp_path, env=env)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    import json

    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert summary["outcome"] == "success"
    scenario = _run([cli, "test", str(examples / "scenarios" / "pick_place_arm_power.yaml")],
                    cwd=tmp_path, env=env)
    assert scenario.returncode == 0, scenario.stdout[-3000:] + scenario.stderr[-3000:]


PLUGIN = '''
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from missionlang.behavior import Behavior, BehaviorContext, Status, StepResult, params_object


class Hold(Behavior):
    name = "hold_example"
    summary = "Holds, then done."
    params_schema = params_object({})
    success_outcomes = ("done",)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.until = t + 1.0

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult("done" if t >= self.until else Status.RUNNING)
'''


def test_a_third_party_behavior_type_checks_against_the_installed_package(
        tmp_path: Path) -> None:
    good = tmp_path / "good_plugin.py"
    good.write_text(PLUGIN, encoding="utf-8")
    # the same plugin with a step() that returns the wrong type: mypy must see it
    bad = tmp_path / "bad_plugin.py"
    bad.write_text(PLUGIN.replace('return StepResult("done" if t >= self.until else '
                                  'Status.RUNNING)', 'return "done"'), encoding="utf-8")
    args = [sys.executable, "-m", "mypy", "--no-incremental", "--strict",
            "--python-version", "3.10"]
    ok = _run([*args, str(good)], cwd=tmp_path, env=_clean_env())
    assert ok.returncode == 0, ok.stdout + ok.stderr
    wrong = _run([*args, str(bad)], cwd=tmp_path, env=_clean_env())
    assert wrong.returncode == 1 and "StepResult" in wrong.stdout, wrong.stdout
