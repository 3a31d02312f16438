"""``missionlang behaviors [NAME]``: the table, one behavior's detail, JSON for both, unknown
names with a suggestion, and broken plugins shown without failing the listing."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import pytest
from typer.testing import CliRunner

from missionlang import registry
from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    params_object,
    quantity_param,
)
from missionlang.cli.app import app
from missionlang.signals import SignalSpec, SignalType


class Probe(Behavior):
    name = "cli_probe"
    summary = "Servo onto a marker, then finish with 'reached'."
    params_schema = params_object({
        "speed": quantity_param("m/s", "Approach speed", default=0.3, exclusive_minimum=0.0,
                                maximum=2.0),
        "mode": {"description": "Approach mode", "enum": ["soft", "hard"], "default": "soft"},
        "target": {"description": "Marker to servo onto", "type": "string"},
    }, required=["target"])
    success_outcomes = ("reached",)
    failure_outcomes = ("lost", "timeout_soft")
    reads = ("pose.z", "cli_source.level")
    publishes = (SignalSpec("cli_probe.error", SignalType.FLOAT, "m", "distance to the goal",
                            source="behavior:cli_probe"),)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


class Source(Behavior):
    name = "cli_source"
    summary = "Publishes a level other behaviors read."
    publishes = (SignalSpec("cli_source.level", SignalType.INT, "", "a level"),)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


class Undescribable(Behavior):
    """Passes the registry's check but its params cannot be listed."""

    name = "cli_odd"
    summary = "odd"
    params_schema = {"type": "object", "properties": ["not", "a", "mapping"]}

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


@pytest.fixture
def probes() -> Iterator[None]:
    reg = registry.behaviors()
    for cls in (Probe, Source):
        reg.register(cls)
    try:
        yield
    finally:
        for cls in (Probe, Source):
            reg.unregister(cls.name)


@dataclass(frozen=True)
class _Dist:
    name: str


@dataclass(frozen=True)
class _EntryPoint:
    name: str
    value: str
    group: str
    dist: _Dist


@pytest.fixture
def broken_plugin(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """A plugin whose module does not import, beside the real ones, in a fresh registry."""
    real = metadata.entry_points
    fake = _EntryPoint("cli_broken", "no_such_plugin_module_xyz:Broken",
                       registry.BEHAVIOR_GROUP, _Dist("shaky-behaviors"))

    def entry_points(group: str | None = None) -> Any:
        found = list(real(group=group)) if group else []
        return [*found, fake] if group == registry.BEHAVIOR_GROUP else found

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    monkeypatch.setattr(registry, "_behaviors", None)  # rebuilt, then restored by monkeypatch
    yield


def _json(output: str) -> Any:
    return json.loads(output)


def _cells(header: str, line: str) -> list[str]:
    """A table row cut at the offsets where the header's column titles start."""
    starts = [i for i, ch in enumerate(header) if ch != " " and (i == 0 or header[i - 1] == " ")]
    ends = [*starts[1:], None]
    return [line[a:b].strip() for a, b in zip(starts, ends, strict=True)]


def test_table_lists_every_behavior(runner: CliRunner, probes: None) -> None:
    result = runner.invoke(app, ["behaviors"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["NAME", "PACKAGE", "SUCCESS", "FAILURE", "SUMMARY"]
    rows = {line.split()[0]: line for line in lines[1:] if line and line[0] != " "}
    assert "wait" in rows and "missionlang" in rows["wait"] and "done" in rows["wait"]
    probe = _cells(lines[0], rows["cli_probe"])
    assert probe == ["cli_probe", "(registered)", "reached", "lost, timeout_soft",
                     "Servo onto a marker, then finish with 'reached'."]
    # Columns line up: every summary starts at the same offset as its header.
    offset = lines[0].index("SUMMARY")
    assert rows["cli_probe"][offset:].startswith("Servo onto")
    assert "Every behavior can also end with 'error'." in result.stdout


def test_table_json(runner: CliRunner, probes: None) -> None:
    result = runner.invoke(app, ["behaviors", "--json"])
    assert result.exit_code == 0, result.output
    items = {item["name"]: item for item in _json(result.stdout)}
    assert {"wait", "cli_probe", "cli_source"} <= set(items)
    assert items["wait"]["package"] == "missionlang"
    assert items["wait"]["entry"] == "missionlang_behaviors.wait:Wait"
    assert items["wait"]["error"] is None
    assert items["cli_probe"]["failure_outcomes"] == ["lost", "timeout_soft"]
    assert items["cli_probe"]["package"] is None
    assert items["cli_probe"]["entry"] == f"{Probe.__module__}:Probe"


def test_detail(runner: CliRunner, probes: None) -> None:
    result = runner.invoke(app, ["behaviors", "cli_probe"])
    assert result.exit_code == 0, result.output
    out = result.stdout
    lines = out.splitlines()
    assert lines[0] == "cli_probe: Servo onto a marker, then finish with 'reached'."
    assert f"  entry    {Probe.__module__}:Probe" in lines
    assert "  blocks   yes: a state running it needs a timeout edge" in lines
    header = lines[lines.index("params (ranges and bare-number defaults in SI units):") + 1]
    params = {row[0]: row for row in (_cells(header, line) for line in lines
                                      if line.startswith(("  speed", "  mode", "  target")))}
    assert params["speed"] == ["speed", "quantity", "m/s", "0.3", "> 0, <= 2",
                               "Approach speed [m/s]"]
    assert params["mode"] == ["mode", "enum", "-", "soft", "-", "Approach mode"]
    assert params["target (required)"] == ["target (required)", "string", "-", "-", "-",
                                           "Marker to servo onto"]
    assert "  success  reached" in lines
    assert "  failure  lost, timeout_soft" in lines
    assert any(line.startswith("  error    always possible") for line in lines)
    reads = lines[lines.index("reads:") + 1:lines.index("publishes:")]
    assert reads[0].split() == ["NAME", "TYPE", "UNIT", "DOC"]
    assert _cells(reads[0], reads[1]) == ["pose.z", "float", "m",
                                          "position z (up) in the mission frame"]
    # A signal another behavior publishes is resolved through that behavior's declarations.
    assert _cells(reads[0], reads[2]) == ["cli_source.level", "int", "-", "a level"]
    at = lines.index("publishes:")
    assert _cells(lines[at + 1], lines[at + 2]) == ["cli_probe.error", "float", "m",
                                                    "distance to the goal"]


def test_detail_json(runner: CliRunner, probes: None) -> None:
    result = runner.invoke(app, ["behaviors", "cli_probe", "--json"])
    assert result.exit_code == 0, result.output
    info = _json(result.stdout)
    assert {"name", "package", "entry", "summary", "params", "success_outcomes",
            "failure_outcomes", "reads", "publishes"} <= set(info)
    params = {p["name"]: p for p in info["params"]}
    assert params["speed"] == {
        "name": "speed", "type": "quantity", "unit": "m/s", "default": 0.3, "minimum": None,
        "maximum": 2.0, "exclusive_minimum": 0.0, "exclusive_maximum": None,
        "required": False, "description": "Approach speed [m/s]"}
    assert params["mode"]["type"] == "enum" and params["mode"]["default"] == "soft"
    assert params["target"]["required"] is True and params["target"]["default"] is None
    assert info["success_outcomes"] == ["reached"]
    assert info["failure_outcomes"] == ["lost", "timeout_soft"]
    assert info["reads"][0] == {"name": "pose.z", "type": "float", "unit": "m",
                                "doc": "position z (up) in the mission frame"}
    assert info["publishes"] == [{"name": "cli_probe.error", "type": "float", "unit": "m",
                                  "doc": "distance to the goal"}]


def test_detail_of_a_builtin(runner: CliRunner) -> None:
    info = _json(runner.invoke(app, ["behaviors", "wait", "--json"]).stdout)
    assert info["package"] == "missionlang" and info["params"][0]["name"] == "duration"
    assert info["params"][0]["minimum"] == 0.0 and info["reads"] == []


def test_unknown_name_exits_1_with_a_suggestion(runner: CliRunner) -> None:
    result = runner.invoke(app, ["behaviors", "wiat"])
    assert result.exit_code == 1
    assert result.stdout == ""
    assert result.stderr.splitlines()[0] == "error: unknown behavior 'wiat'"
    assert "did you mean 'wait'?" in result.stderr
    result = runner.invoke(app, ["behaviors", "wiat", "--json"])
    assert result.exit_code == 1 and "did you mean 'wait'?" in result.stderr


def test_a_broken_plugin_is_a_row_not_a_failure(runner: CliRunner, broken_plugin: None) -> None:
    result = runner.invoke(app, ["behaviors"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    row = next(line for line in lines if line.startswith("cli_broken"))
    assert _cells(lines[0], row)[:4] == ["cli_broken", "shaky-behaviors", "-", "-"]
    assert "ERROR: behavior 'cli_broken' from package 'shaky-behaviors'" in row
    assert "failed to load" in row
    assert "ModuleNotFoundError" in row
    assert any(line.startswith("wait ") for line in result.stdout.splitlines())
    assert "warning: 1 of" in result.stderr

    assert runner.invoke(app, ["behaviors", "--strict"]).exit_code == 1

    result = runner.invoke(app, ["behaviors", "--json"])
    assert result.exit_code == 0
    items = {item["name"]: item for item in _json(result.stdout)}
    broken = items["cli_broken"]
    assert broken["package"] == "shaky-behaviors"
    assert broken["entry"] == "no_such_plugin_module_xyz:Broken"
    assert "failed to load: ModuleNotFoundError" in broken["error"]
    assert items["wait"]["error"] is None

    result = runner.invoke(app, ["behaviors", "cli_broken"])
    assert result.exit_code == 1
    assert "error: behavior 'cli_broken' from package 'shaky-behaviors'" in result.stderr
    assert "hint: fix or reinstall the package 'shaky-behaviors'" in result.stderr


def test_a_class_that_cannot_be_described_is_a_row(runner: CliRunner) -> None:
    reg = registry.behaviors()
    reg.register(Undescribable)
    try:
        result = runner.invoke(app, ["behaviors"])
        assert result.exit_code == 0, result.output
        row = next(line for line in result.stdout.splitlines() if line.startswith("cli_odd"))
        assert "ERROR: behavior 'cli_odd' could not be described: AttributeError" in row
        assert runner.invoke(app, ["behaviors", "--strict"]).exit_code == 1
        result = runner.invoke(app, ["behaviors", "cli_odd"])
        assert result.exit_code == 1 and "could not be described" in result.stderr
    finally:
        reg.unregister("cli_odd")


def test_no_heavy_imports_on_the_listing(runner: CliRunner) -> None:
    # The listing must not pay for jsonschema (the conformance checker's dependency).
    import subprocess
    import sys

    code = ("import sys\nfrom missionlang.cli.app import app\n"
            "try:\n    app(['behaviors'])\nexcept SystemExit:\n    pass\n"
            "print('jsonschema' in sys.modules)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.stdout.strip().splitlines()[-1] == "False", proc.stdout + proc.stderr
