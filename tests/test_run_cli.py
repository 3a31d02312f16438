"""``missionlang run`` as a user runs it: end report, exit codes, summary JSON, events scripts,
interactive input, replay, and every kind of bad input answered without a traceback."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app
from missionlang.runlog import read_log

PREFLIGHT = "missions/preflight.yaml"
SUMMARY_KEYS = {"outcome", "final_state", "sim_time_s", "wall_time_s", "ticks", "transitions",
                "unhandled_events", "faults"}


def _events(tmp_path: Path, text: str = "- {at: 3 s, event: go}\n") -> Path:
    path = tmp_path / "events.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_run_to_success(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    summary_path = tmp_path / "summary.json"
    result = runner.invoke(app, ["run", PREFLIGHT, "--events", str(_events(tmp_path)),
                                 "--summary-json", str(summary_path)])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "success: reached the final state 'ready' (success)"
    assert "  final state   ready" in lines
    assert any(line.startswith("  sim time      3.000 s in 151 ticks") for line in lines)
    assert "  transitions   7" in lines
    assert "        3.000 s  waiting_for_go -> ready  [event]" in lines
    assert "  faults        none" in lines
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert SUMMARY_KEYS <= set(summary)
    assert summary["outcome"] == "success" and summary["final_state"] == "ready"
    assert summary["ticks"] == 151 and summary["sim_time_s"] == 3.0
    assert all(set(t) == {"t", "from", "to", "trigger", "recovery", "transition"}
               for t in summary["transitions"])
    assert [t["to"] for t in summary["transitions"]][-1] == "ready"


def test_until_is_a_timeout_exit_1(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    summary_path = tmp_path / "summary.json"
    result = runner.invoke(app, ["run", PREFLIGHT, "--until", "2 s", "--quiet",
                                 "--summary-json", str(summary_path)])
    assert result.exit_code == 1
    assert result.stdout == ""  # --quiet
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert summary["outcome"] == "timeout" and summary["final_state"] == "waiting_for_go"


def test_mission_failure_exit_1(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    events = _events(tmp_path, "- {at: 0.5 s, event: cancel}\n")
    result = runner.invoke(app, ["run", PREFLIGHT, "--events", str(events)])
    assert result.exit_code == 1
    assert result.stdout.startswith("failure: reached the final state 'aborted' (failure)")
    assert "waiting_for_handover -> aborted  [interrupt]" in result.stdout


def test_set_overrides_a_param(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    summary_path = tmp_path / "summary.json"
    result = runner.invoke(app, ["run", PREFLIGHT, "--set", "settle=2s", "--until", "5 s",
                                 "--summary-json", str(summary_path)])
    assert result.exit_code == 1, result.output
    transitions = json.loads(summary_path.read_text(encoding="utf-8"))["transitions"]
    assert transitions[1]["t"] == 3.0  # handover at 1 s, then 2 s of settling


def test_compile_problems_print_exactly_as_validate(runner: CliRunner, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("missionlang: 1\nname: bad\ninitial: a\nstates:\n  a:\n    behavior: wiat\n"
                   "    transitions:\n      - after: -2 s\n        to: b\n", encoding="utf-8")
    validated = runner.invoke(app, ["validate", str(bad)])
    ran = runner.invoke(app, ["run", str(bad)])
    assert ran.exit_code == validated.exit_code == 1
    assert ran.stdout == validated.stdout
    assert "ML301: unknown behavior 'wiat'" in ran.stdout


def test_bad_set_is_reported_like_validate(runner: CliRunner, in_repo: Path) -> None:
    result = runner.invoke(app, ["run", PREFLIGHT, "--set", "setle=1s"])
    assert result.exit_code == 1
    assert "--set: ML305: --set setle=1s: the mission has no param 'setle'" in result.stdout


@pytest.mark.parametrize("args, text", [
    (["run", "missions/nope.yaml"], "no such file: missions/nope.yaml"),
    (["run", PREFLIGHT, "--adapter", "kinematc"], "did you mean 'kinematic'?"),
    (["run", PREFLIGHT, "--until", "2 parsec"], "unknown unit 'parsec'"),
    (["run", PREFLIGHT, "--until", "3 m"], "expected a duration"),
    (["run", PREFLIGHT, "--until", "-3 s"], "zero or more"),
    (["run", PREFLIGHT, "--telemetry-rate", "fast"], "is not a rate"),
    (["run", PREFLIGHT, "--events", "nope.yaml"], "no such file: nope.yaml"),
    (["run", PREFLIGHT, "--world", "nope.yaml"], "no such file: nope.yaml"),
    (["run", PREFLIGHT, "--log", "no/such/dir/run.jsonl"], "no such folder"),
    (["run", PREFLIGHT, "--adapter", "replay"], "--world RUN.jsonl"),
    (["run", PREFLIGHT, "--seed", "x"], "'x' is not a valid int"),
])
def test_bad_input_is_a_message_not_a_traceback(runner: CliRunner, in_repo: Path,
                                                args: list[str], text: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 1, result.output  # bad input, on the command line or in a file
    assert text in " ".join(result.output.replace("│", " ").split())
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_bad_events_script_exit_1_with_location(runner: CliRunner, in_repo: Path,
                                                tmp_path: Path) -> None:
    events = _events(tmp_path, "- {at: 3 s, event: go}\n- {at: soon, event: go}\n")
    result = runner.invoke(app, ["run", PREFLIGHT, "--events", str(events)])
    assert result.exit_code == 1
    assert f"{events}:2:8: ML306: 'at':" in result.stderr
    assert result.stdout == ""


def test_undeclared_event_is_warned_and_unhandled(runner: CliRunner, in_repo: Path,
                                                  tmp_path: Path) -> None:
    events = _events(tmp_path, "- {at: 1 s, event: gogo}\n- {at: 3 s, event: go}\n")
    summary_path = tmp_path / "s.json"
    result = runner.invoke(app, ["run", PREFLIGHT, "--events", str(events),
                                 "--summary-json", str(summary_path)])
    assert result.exit_code == 0
    assert f"{events}:1:20: ML304: warning: event 'gogo' is not declared" in result.stderr
    assert "did you mean 'go'?" in result.stderr
    assert "  unhandled     gogo at 1 s" in result.stdout
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert summary["unhandled_events"] == [{"t": 1.0, "event": "gogo"}]


def test_interactive_reads_events_from_stdin(runner: CliRunner, in_repo: Path) -> None:
    result = runner.invoke(app, ["run", PREFLIGHT, "--interactive", "--until", "1 s"],
                           input="cancel\n")
    assert result.exit_code == 1, result.output
    assert "waiting_for_handover -> aborted  [interrupt]" in result.stdout
    assert "interactive: type an event" in result.stderr
    # the event typed before the run starts is pending at t = 0, so the first status line
    # already shows where it led
    assert "  t =      0.00 s   aborted" in result.stderr


def test_replay_on_the_cli(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    first = runner.invoke(app, ["run", PREFLIGHT, "--events", str(_events(tmp_path)),
                                "--log", str(log), "--summary-json", str(tmp_path / "a.json")])
    assert first.exit_code == 0
    again = runner.invoke(app, ["run", PREFLIGHT, "--adapter", "replay", "--world", str(log),
                                "--summary-json", str(tmp_path / "b.json")])
    assert again.exit_code == 0, again.output
    a, b = (json.loads((tmp_path / n).read_text(encoding="utf-8"))["transitions"]
            for n in ("a.json", "b.json"))
    assert a == b
    assert read_log(log).complete
    with_events = runner.invoke(app, ["run", PREFLIGHT, "--adapter", "replay", "--world",
                                      str(log), "--events", str(_events(tmp_path)), "-q"])
    assert "already delivers the events recorded" in with_events.stderr


def test_mission_adapter_not_installed_falls_back(runner: CliRunner, tmp_path: Path,
                                                  repo: Path) -> None:
    text = (repo / PREFLIGHT).read_text(encoding="utf-8").replace(
        "rate: 50 Hz", "rate: 50 Hz\nadapter: sim_of_the_future")
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "platform_checks.yaml").write_text(
        (repo / "missions" / "lib" / "platform_checks.yaml").read_text(encoding="utf-8"),
        encoding="utf-8")
    path = tmp_path / "preflight.yaml"
    path.write_text(text, encoding="utf-8")
    result = runner.invoke(app, ["run", str(path), "--until", "0.1 s", "-q"])
    assert result.exit_code == 1, result.output
    assert "adapter 'sim_of_the_future', which is not installed; running on 'sim'" \
        in " ".join(result.stderr.split())


def test_log_and_report_paths(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    result = runner.invoke(app, ["run", PREFLIGHT, "--until", "0.5 s", "--log", str(log),
                                 "--telemetry-rate", "0"])
    assert result.exit_code == 1
    assert f"  log           {log}" in result.stdout
    data = read_log(log)
    assert data.of_type("telemetry") == [] and data.end is not None


def test_events_switch_an_autonomous_mission_to_driven(runner: CliRunner, tmp_path: Path
                                                       ) -> None:
    mission = tmp_path / "m.yaml"
    mission.write_text(textwrap.dedent("""\
        missionlang: 1
        name: auto
        params: {autonomous: true}
        events: {go: proceed}
        initial: a
        states:
          a:
            transitions:
              - when: $autonomous
                to: done
              - event: go
                to: done
          done: {final: success}
        """), encoding="utf-8")
    script = tmp_path / "events.yaml"
    script.write_text("- {at: 0.5 s, event: go}\n", encoding="utf-8")
    args = ["run", str(mission), "--adapter", "kinematic", "--summary-json"]
    alone = runner.invoke(app, [*args, str(tmp_path / "a.json"), "-q"])
    assert alone.exit_code == 0
    assert json.loads((tmp_path / "a.json").read_text())["sim_time_s"] == 0.0
    driven = runner.invoke(app, [*args, str(tmp_path / "b.json"), "--events", str(script)])
    assert driven.exit_code == 0, driven.output
    assert "its 'autonomous' param is false" in driven.stderr
    assert json.loads((tmp_path / "b.json").read_text())["sim_time_s"] == pytest.approx(0.5)
    forced = runner.invoke(app, [*args, str(tmp_path / "c.json"), "-q", "--events", str(script),
                                 "--set", "autonomous=true"])
    assert forced.exit_code == 0
    assert json.loads((tmp_path / "c.json").read_text())["sim_time_s"] == 0.0
