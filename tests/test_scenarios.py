"""Scenario tests: the shipped scenarios pass, failing expectations fail with a reason, bad
scenarios are diagnosed with line and column, and `missionlang test` reports in three formats."""

from __future__ import annotations

import json
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app
from missionlang.diagnostics import render_text
from missionlang.scenario import load_scenario, run_scenario

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((REPO / "scenarios").glob("*.yaml"))


def write(tmp_path: Path, body: str, name: str = "s.yaml") -> Path:
    (tmp_path / "missions").mkdir(exist_ok=True)
    for f in ("preflight.yaml", "lib/platform_checks.yaml"):
        target = tmp_path / "missions" / f
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text((REPO / "missions" / f).read_text())
    p = tmp_path / name
    p.write_text("scenario: 1\nname: t\nmission: missions/preflight.yaml\n" +
                 textwrap.dedent(body), encoding="utf-8")
    return p


def test_there_are_scenarios() -> None:
    assert len(SCENARIOS) >= 3


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_pass(path: Path) -> None:
    scenario, problems = load_scenario(path)
    assert scenario is not None, [d.message for d in problems]
    result = run_scenario(scenario)
    assert result.passed, result.failures
    assert result.ticks > 0 and result.trace


def test_a_wrong_expectation_fails_with_the_reason(tmp_path: Path) -> None:
    path = write(tmp_path, """
    adapter: kinematic  # its battery drains from the start, armed or not
    timeline:
      - {at: 5 s, event: go}
    expect:
      - {state: ready, within: [1 s, 2 s]}
      - {state: settling, never: true}
      - {final: failure}
      - {final_state: aborted}
      - {signal: battery.percent, min: 99.9}
    """)
    scenario, problems = load_scenario(path)
    assert scenario is not None, problems
    result = run_scenario(scenario)
    assert not result.passed
    assert len(result.failures) == 5
    assert "state 'ready' is entered within [1 s, 2 s]: it was entered at 5 s" in \
        result.failures[0]
    assert "it was entered at 1 s" in result.failures[1]
    assert "it ended in success" in result.failures[2]
    assert "it ended in state 'ready'" in result.failures[3]
    assert "it went down to" in result.failures[4]


def test_injected_values_hold_until_their_end(tmp_path: Path) -> None:
    path = write(tmp_path, """
    until: 20 s
    signals: {autopilot.sdk_mode: false}
    timeline:
      - {at: 2 s, set: {autopilot.sdk_mode: true}, until: 2.5 s}
      - {at: 4 s, set: {autopilot.sdk_mode: null}}
    expect:
      - {state: settling, within: [5 s, 5.1 s]}
    """)
    scenario, problems = load_scenario(path)
    assert scenario is not None, problems
    result = run_scenario(scenario)
    assert result.passed, result.failures  # 0.5 s of SDK mode is not the 1 s the mission wants


@pytest.mark.parametrize(("body", "code", "line", "column"), [
    ("expect:\n  - {state: redy}\n", "ML300", 5, 13),
    ("timeline:\n  - {at: 1 s, event: goo}\nexpect:\n  - {final: success}\n", "ML304", 5, 22),
    ("timeline:\n  - {at: 1 s, set: {battery.prcent: 1}}\nexpect:\n  - {final: success}\n",
     "ML401", 5, 21),
    ("expect:\n  - {final: sucess}\n", "ML203", 5, 13),
    ("expect:\n  - {state: ready, final: success}\n", "ML204", 5, 5),
    ("until: 5 parsecs\nexpect:\n  - {final: success}\n", "ML306", 4, 8),
    ("expect: []\n", "ML203", 4, 9),
    ("expectations: []\n", "ML201", 4, 1),
])
def test_bad_scenarios_are_diagnosed(tmp_path: Path, body: str, code: str, line: int,
                                     column: int) -> None:
    scenario, problems = load_scenario(write(tmp_path, body))
    assert scenario is None
    assert (problems[0].code, problems[0].line, problems[0].column) == (code, line, column)


def test_a_scenario_whose_mission_is_broken_reports_the_mission(tmp_path: Path) -> None:
    path = write(tmp_path, "params: {settle: 2 m}\nexpect:\n  - {final: success}\n")
    scenario, problems = load_scenario(path)
    assert scenario is None
    assert (problems[0].code, problems[0].line, problems[0].column) == ("ML306", 4, 18)
    assert problems[0].message.startswith("param 'settle': expected a duration")


def test_cli_formats_and_exit_codes(tmp_path: Path, runner: CliRunner) -> None:
    good = str(SCENARIOS[0])
    bad = write(tmp_path, "timeline:\n  - {at: 5 s, event: go}\nexpect:\n  - {final: failure}\n")
    result = runner.invoke(app, ["test", good])
    assert result.exit_code == 0 and result.output.splitlines()[-1] == "1 passed, 0 failed"
    result = runner.invoke(app, ["test", good, str(bad)])
    assert result.exit_code == 1 and "FAIL t" in result.output
    result = runner.invoke(app, ["test", "--format", "json", good, str(bad)])
    items = json.loads(result.output)
    assert [i["passed"] for i in items] == [True, False] and items[0]["transitions"]
    out = tmp_path / "junit.xml"
    result = runner.invoke(app, ["test", "--format", "junit", "-o", str(out), good, str(bad)])
    suite = ET.fromstring(out.read_text())
    assert suite.get("tests") == "2" and suite.get("failures") == "1"
    assert runner.invoke(app, ["test", str(tmp_path / "nope.yaml")]).exit_code == 1


def test_cli_reports_a_bad_scenario_with_its_position(tmp_path: Path,
                                                      runner: CliRunner) -> None:
    bad = write(tmp_path, "expect:\n  - {state: redy}\n")
    result = runner.invoke(app, ["test", str(bad)])
    assert result.exit_code == 1
    assert f"{bad}:5:13: ML300: mission 'preflight' has no state 'redy'" in result.output


def test_a_fault_step_is_injected_into_the_sim(tmp_path: Path) -> None:
    path = write(tmp_path, """
    adapter: sim
    params: {settle: 3 s}
    until: 15 s
    timeline:
      - {at: 4.05 s, fault: pilot_takeover, until: 5 s}
    expect:
      - {state: checks, within: [4 s, 4.05 s]}
      - {state: waiting_for_handover, within: [4.05 s, 4.15 s]}
      - {state: waiting_for_go, within: [9 s, 11 s]}
    """)
    scenario, problems = load_scenario(path)
    assert scenario is not None, problems
    assert scenario.timeline[0].fault is not None
    result = run_scenario(scenario)
    assert result.passed, result.failures


@pytest.mark.parametrize(("step", "message"), [
    ("{at: 1 s, fault: marker_lots, until: 2 s}", "ML316: unknown fault 'marker_lots'"),
    ("{at: 1 s, fault: external_force, with: {x: 3 N}}",
     "ML316: fault 'external_force' needs 'until' (when it ends)"),
    ("{at: 1 s, fault: external_force, with: {x: 3 m}, until: 2 s}",
     "ML316: fault 'external_force': 'x' is in N, got '3 m'"),
    ("{at: 1 s, fault: battery_drop, with: {percentage: 20 %}}",
     "ML316: fault 'battery_drop' has no argument 'percentage'"),
    ("{at: 1 s, fault: marker_lost, with: {marker: 1.5}, until: 2 s}",
     "ML316: fault 'marker_lost': 'marker' must be a whole number"),
])
def test_bad_fault_steps_are_diagnosed(tmp_path: Path, step: str, message: str) -> None:
    path = write(tmp_path, f"""
    timeline:
      - {step}
    expect:
      - {{final: success}}
    """)
    scenario, problems = load_scenario(path)
    assert scenario is None
    text = "\n".join(render_text([p]) for p in problems)
    assert message in text, text
    assert f"{path}:" in text or "s.yaml:" in text


def test_a_fault_the_adapter_cannot_inject_is_a_clear_cli_error(
        tmp_path: Path) -> None:
    path = write(tmp_path, """
    adapter: kinematic
    timeline:
      - {at: 1 s, fault: imu_nan, until: 2 s}
    expect:
      - {final: success}
    """)
    result = CliRunner().invoke(app, ["test", str(path)])
    assert result.exit_code == 1
    assert "adapter 'kinematic' cannot inject the fault 'imu_nan'" in result.output
    assert "Traceback" not in result.output


def test_coverage_reports_recovery_edges_first(tmp_path: Path) -> None:
    repo_scenarios = Path(__file__).resolve().parents[1] / "scenarios"
    result = CliRunner().invoke(app, ["test", str(repo_scenarios), "--coverage"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert "coverage of pick_place (missions/pick_place.yaml): recovery edges 18/18" in out
    assert "coverage of preflight (missions/preflight.yaml): recovery edges 2/2" in out
    assert "coverage of sensor_place (missions/sensor_place.yaml): recovery edges 11/11" in out
    # One scenario alone leaves edges untaken: recovery edges first, the untaken ones first.
    one = CliRunner().invoke(app, ["test", str(repo_scenarios / "pick_place_marker_lost.yaml"),
                                   "--coverage"])
    report = one.output[one.output.index("coverage of pick_place"):].splitlines()
    assert "recovery edges 1/18" in report[0]
    lines = [line for line in report[1:] if line.strip()]
    kinds = ["recovery" in line.split("(")[0] for line in lines]
    assert kinds == sorted(kinds, reverse=True) and kinds.count(True) == 18
    assert all(line.split()[:2] == ["NEVER", "recovery"] for line in lines[:17])
    assert "pre_pick -> reset_visual_servoing  outcome 'lost'" in lines[17]
    as_json = CliRunner().invoke(app, ["test", str(repo_scenarios), "--coverage", "-f", "json"])
    data = json.loads(as_json.output)
    (cover,) = [c for c in data["coverage"] if c["mission"] == "preflight"]
    assert (cover["recovery_edges_covered"], cover["recovery_edges"]) == (2, 2)
    taken = {e["id"]: e["count"] for e in cover["edges_detail"]}
    assert taken["checks#2"] == 3 and taken["interrupt#0"] == 1  # preflight_cancelled
    assert len(data["scenarios"]) == len(list(repo_scenarios.glob("*.yaml")))


PASS_THROUGH = """\
missionlang: 1
name: pass_through
adapter: kinematic
initial: idle
safe_state: stopped
states:
  idle:
    transitions:
      - {after: 1 s, to: flash}
  flash:                      # entered and left in the same tick (a chain)
    transitions:
      - {when: "t >= 0", to: group}
  group:                      # a composite passed through in that tick too
    initial: inner
    states:
      inner:
        transitions:
          - {when: "t >= 0", to: done}
  done: {final: success}
  stopped: {final: failure}
"""


def test_a_state_entered_and_left_in_one_tick_counts_as_entered(tmp_path: Path) -> None:
    """The scenario judges every entry the interpreter made, not the configuration between
    ticks: before this, 'flash' and 'group.inner' were 'never entered'."""
    (tmp_path / "m.yaml").write_text(PASS_THROUGH, encoding="utf-8")
    right = tmp_path / "right.yaml"
    right.write_text("scenario: 1\nname: right\nmission: m.yaml\nuntil: 3 s\nexpect:\n"
                     "  - {state: flash, within: [1 s, 1 s]}\n"
                     "  - {state: group, within: [1 s, 1 s]}\n"
                     "  - {state: group.inner, within: [1 s, 1 s]}\n"
                     "  - {final: success}\n", encoding="utf-8")
    scenario, problems = load_scenario(right)
    assert scenario is not None, problems
    result = run_scenario(scenario)
    assert result.passed, result.failures
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("scenario: 1\nname: wrong\nmission: m.yaml\nuntil: 3 s\nexpect:\n"
                     "  - {state: flash, never: true}\n"
                     "  - {state: group.inner, never: true}\n", encoding="utf-8")
    scenario, problems = load_scenario(wrong)
    assert scenario is not None, problems
    result = run_scenario(scenario)
    assert not result.passed
    assert [f.split(": ", 2)[-1] for f in result.failures] == [
        "it was entered at 1 s", "it was entered at 1 s"]


def _failures(folder: Path, expect: str) -> list[str]:
    """The failure reasons of a 3 s scenario of folder/m.yaml with these expectations."""
    path = folder / "s.yaml"
    path.write_text("scenario: 1\nname: s\nmission: m.yaml\nuntil: 3 s\nexpect:\n" + expect,
                    encoding="utf-8")
    scenario, problems = load_scenario(path)
    assert scenario is not None, [d.message for d in problems]
    return [f.split(": ", 2)[-1] for f in run_scenario(scenario).failures]


def test_sequence_active_and_count_are_judged_on_the_trace(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text(PASS_THROUGH, encoding="utf-8")

    def run(body: str) -> list[str]:
        return _failures(tmp_path, body)

    assert run("  - {sequence: [idle, flash, group.inner, done]}\n"
               "  - {sequence: [flash, done], within: [1 s, 1 s]}\n"
               "  - {active: idle, at: 0.5 s}\n"
               "  - {active: done, at: 1 s}\n"
               "  - {state: flash, count: 1}\n"
               "  - {state: idle, count: 0, within: [0.5 s, 3 s]}\n") == []
    assert run("  - {sequence: [flash, idle]}\n"
               "  - {active: flash, at: 1 s}\n"
               "  - {state: flash, count: 2}\n") == [
        "after flash, 'idle' was never entered (entered, in order: idle, flash, group, "
        "group.inner, done)",
        "at 1 s the active states were done",
        "it was entered 1 time (at 1 s)"]


def test_new_expectations_are_checked_like_the_others(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text(PASS_THROUGH, encoding="utf-8")
    path = tmp_path / "s.yaml"
    path.write_text("scenario: 1\nname: s\nmission: m.yaml\nexpect:\n"
                    "  - {sequence: [idle, nowhere]}\n  - {active: idle}\n", encoding="utf-8")
    scenario, problems = load_scenario(path)
    assert scenario is None
    text = render_text(problems)
    assert ":6:" in text  # {active: idle} without 'at' breaks the schema at its line


def test_signal_bounds_read_variables_and_behavior_signals(tmp_path: Path) -> None:
    mission = PASS_THROUGH.replace(
        "name: pass_through\n", "name: pass_through\nvariables:\n  n: 0\n").replace(
        "      - {after: 1 s, to: flash}\n",
        "      - {after: 1 s, to: flash, do: [{set: {n: 5}}]}\n")
    (tmp_path / "m.yaml").write_text(mission, encoding="utf-8")

    def failures(body: str) -> list[str]:
        return _failures(tmp_path, body)

    assert failures("  - {signal: var.n, max: 0, within: [0 s, 0.9 s]}\n"
                    "  - {signal: var.n, min: 5, within: [1 s, 3 s]}\n") == []
    assert failures("  - {signal: var.n, max: 4}\n") == ["it went up to 5"]
    path = tmp_path / "bad.yaml"
    path.write_text("scenario: 1\nname: s\nmission: m.yaml\nexpect:\n"
                    "  - {signal: var.m, max: 1}\n", encoding="utf-8")
    scenario, problems = load_scenario(path)
    assert scenario is None and "unknown signal 'var.m'" in render_text(problems)
