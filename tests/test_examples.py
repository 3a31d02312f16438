"""``missionlang examples``: the shipped missions, laid out to run from a folder of the user's,
and every way that copying can go wrong."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app
from missionlang.examples import copy_examples, list_examples
from missionlang.loader import load_file

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def examples(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dest = tmp_path_factory.mktemp("ex") / "examples"
    result = CliRunner().invoke(app, ["examples", str(dest)])
    assert result.exit_code == 0, result.output
    return dest


def test_every_shipped_file_is_copied(examples: Path) -> None:
    missions = sorted(p.relative_to(REPO / "missions").as_posix()
                      for p in (REPO / "missions").rglob("*.yaml"))
    scenarios = sorted("scenarios/" + p.relative_to(REPO / "scenarios").as_posix()
                       for p in (REPO / "scenarios").rglob("*.yaml"))
    schemas = sorted(f"schemas/{p.name}" for p in (REPO / "schemas").glob("*.json"))
    copied = sorted(p.relative_to(examples).as_posix() for p in examples.rglob("*")
                    if p.is_file())
    assert copied == sorted(missions + scenarios + schemas)
    assert [e.path for e in list_examples()] == [p for p in missions + scenarios + schemas]


def test_modelines_and_scenario_paths_point_at_the_copies(examples: Path) -> None:
    for f in examples.rglob("*.yaml"):
        first = f.read_text(encoding="utf-8").splitlines()[0]
        assert first.startswith("# yaml-language-server: $schema="), f
        schema = (f.parent / first.split("=", 1)[1]).resolve()
        assert schema.is_file() and schema.parent == (examples / "schemas").resolve(), f
    for f in (examples / "scenarios").glob("*.yaml"):
        data = load_file(f).data
        assert isinstance(data, dict)
        mission = (f.parent / data["mission"]).resolve()
        assert mission.parent == examples.resolve() and mission.is_file(), f
        if "world" in data:
            assert (f.parent / data["world"]).resolve().is_file(), f


def test_only_paths_change(examples: Path) -> None:
    """Apart from the modeline and a scenario's mission/world line, a copy is the original."""
    original = (REPO / "scenarios" / "sensor_place_adhesion_fails.yaml").read_text("utf-8")
    copy = (examples / "scenarios" / "sensor_place_adhesion_fails.yaml").read_text("utf-8")
    changed = [(a, b) for a, b in zip(original.splitlines(), copy.splitlines(), strict=True)
               if a != b]
    # scenarios/ sits beside schemas/ in both layouts, so only the mission's path changes
    assert changed == [("mission: ../missions/sensor_place.yaml", "mission: ../sensor_place.yaml")]
    assert (REPO / "missions" / "pick_place.yaml").read_text("utf-8").replace(
        "$schema=../schemas/", "$schema=schemas/") == (examples / "pick_place.yaml").read_text(
        "utf-8")


def test_the_copies_validate_lint_and_their_scenarios_pass(examples: Path) -> None:
    runner = CliRunner()
    validate = runner.invoke(app, ["validate", str(examples)])
    assert validate.exit_code == 0, validate.output
    files = len(list(examples.rglob("*.yaml")))
    assert validate.output.splitlines()[-1] == f"ok: {files} files valid"
    lint = runner.invoke(app, ["lint", str(examples), "--strict"])
    assert lint.exit_code == 0, lint.output
    test = runner.invoke(app, ["test", str(examples / "scenarios" / "preflight_ready.yaml"),
                               str(examples / "scenarios" / "preflight_cancelled.yaml")])
    assert test.exit_code == 0, test.output


def test_a_second_copy_writes_nothing_and_a_changed_file_is_not_overwritten(
        tmp_path: Path) -> None:
    runner = CliRunner()
    assert runner.invoke(app, ["examples", str(tmp_path)]).exit_code == 0
    again = runner.invoke(app, ["examples", str(tmp_path)])
    assert again.exit_code == 0 and again.output.startswith("0 of ")
    mine = tmp_path / "pick_place.yaml"
    mine.write_text("# my own edits\n", encoding="utf-8")
    refused = runner.invoke(app, ["examples", str(tmp_path)])
    assert refused.exit_code == 1
    assert "already exist with other content" in refused.stderr and "--force" in refused.stderr
    assert mine.read_text(encoding="utf-8") == "# my own edits\n"  # nothing lost
    forced = runner.invoke(app, ["examples", str(tmp_path), "--force"])
    assert forced.exit_code == 0 and forced.output.startswith("1 of ")
    assert mine.read_text(encoding="utf-8").startswith("# yaml-language-server")


@pytest.mark.parametrize("kind", ["file", "under_a_file", "nul", "dir_in_the_way"])
def test_bad_destinations_are_clear_errors(tmp_path: Path, kind: str) -> None:
    if kind == "file":
        dest = tmp_path / "f"
        dest.write_text("x", encoding="utf-8")
        message = "is not a folder"
    elif kind == "under_a_file":
        (tmp_path / "f").write_text("x", encoding="utf-8")
        dest = tmp_path / "f" / "sub"
        message = "cannot write"
    elif kind == "nul":  # refused before the command runs, as for every command
        dest = Path(str(tmp_path) + "/a\0b")
        message = "NUL byte"
        result = CliRunner().invoke(app, ["examples", str(dest)])
        assert result.exit_code == 1 and message in result.stderr
        return
    else:
        dest = tmp_path / "d"
        (dest / "pick_place.yaml").mkdir(parents=True)
        message = "is in the way"
    result = CliRunner().invoke(app, ["examples", str(dest)])
    assert result.exit_code == 1, result.output
    assert message in result.stderr and "hint:" in result.stderr
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_list_names_each_file_with_its_kind() -> None:
    result = CliRunner().invoke(app, ["examples", "--list"])
    assert result.exit_code == 0
    lines = result.output.splitlines()
    pick = next(x for x in lines if x.startswith("pick_place.yaml "))
    assert " mission " in pick and "The paper's pick-and-place" in pick
    assert any(x.startswith("lib/launch.yaml ") and " sub-mission " in x for x in lines)
    assert any(x.startswith("scenarios/pick_place_arm_power.yaml ") and " scenario " in x
               for x in lines)
    assert any(x.startswith("worlds/table_shelf.yaml ") and " world " in x for x in lines)


def test_copy_examples_returns_what_it_wrote(tmp_path: Path) -> None:
    written = copy_examples(tmp_path / "x")
    assert len(written) == len(list_examples()) and all(p.is_file() for p in written)


def test_the_tutorial_works_in_an_examples_folder(examples: Path) -> None:
    import re

    text = (REPO / "docs" / "tutorial.md").read_text(encoding="utf-8")
    files = dict(re.findall(r"^```yaml file=(\S+)\n(.*?)^```$", text, re.M | re.S))
    here = examples / "tutorial"
    here.mkdir(exist_ok=True)
    (here / "hop.yaml").write_text(files["hop.yaml"], encoding="utf-8")
    first = files["hop.yaml"].splitlines()[0]
    assert (here / first.split("=", 1)[1]).is_file()  # ../schemas/mission.schema.json
    result = CliRunner().invoke(app, ["validate", str(here / "hop.yaml")])
    assert result.exit_code == 0, result.output
