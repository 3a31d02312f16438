"""docs/tutorial.md works: its files, written where the tutorial writes them (a folder in the
repository root), validate, lint, run, draw, test and measure as the tutorial says."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from _graphviz import require_dot
from missionlang.cli.app import app

REPO = Path(__file__).resolve().parents[1]
TUTORIAL = REPO / "docs" / "tutorial.md"
_FILE = re.compile(r"^```yaml file=(\S+)\n(.*?)^```$", re.M | re.S)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tutorial's folder: next to schemas/ as in the repository (the files name
    ../schemas/...), with the tutorial's files written into it."""
    root = tmp_path_factory.mktemp("repo")
    shutil.copytree(REPO / "schemas", root / "schemas")
    here = root / "tutorial"
    here.mkdir()
    for name, text in _FILE.findall(TUTORIAL.read_text(encoding="utf-8")):
        (here / name).write_text(text, encoding="utf-8")
    return here


def _cli(folder: Path, monkeypatch: pytest.MonkeyPatch, *args: str) -> tuple[int, str]:
    monkeypatch.chdir(folder)
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output


def test_the_tutorial_has_its_files(folder: Path) -> None:
    assert sorted(p.name for p in folder.iterdir()) == [
        "first_pick.yaml", "hop.yaml", "marker_lost.yaml", "reliable_pick.yaml"]


@pytest.mark.parametrize("mission", ["hop.yaml", "first_pick.yaml", "reliable_pick.yaml"])
def test_each_mission_validates_and_runs_to_success(
        folder: Path, monkeypatch: pytest.MonkeyPatch, mission: str) -> None:
    assert _cli(folder, monkeypatch, "validate", mission)[0] == 0
    code, output = _cli(folder, monkeypatch, "run", mission, "-q", "--summary-json", "s.json")
    assert code == 0, output
    assert json.loads((folder / "s.json").read_text())["outcome"] == "success"


def test_the_linter_finds_first_picks_gaps_and_passes_the_reliable_one(
        folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    code, output = _cli(folder, monkeypatch, "lint", "first_pick.yaml")
    assert code == 0 and "L003" in output and "taking_off: outcome 'manual'" in output
    code, output = _cli(folder, monkeypatch, "lint", "reliable_pick.yaml", "--strict")
    assert code == 0, output


def test_the_scenario(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    code, output = _cli(folder, monkeypatch, "test", "marker_lost.yaml", "--coverage")
    assert code == 0, output
    assert "PASS marker_lost" in output and "NEVER" in output


def test_the_picture(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    require_dot()
    code, output = _cli(folder, monkeypatch, "graph", "reliable_pick.yaml", "--format", "svg",
                        "-o", "reliable_pick.svg")
    assert code == 0, output
    assert (folder / "reliable_pick.svg").read_text().lstrip().startswith("<?xml")


def test_a_small_campaign(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    code, output = _cli(folder, monkeypatch, "campaign", "reliable_pick.yaml", "--trials", "2",
                        "--compare", "first_pick.yaml", "--json", "c.json", "-q")
    assert code == 0, output
    report = json.loads((folder / "c.json").read_text())
    assert report["trials"] == 2 and "compare" in report
