"""``missionlang validate`` and ``schema`` as a user runs them: formats, exit codes, folders."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from missionlang.cli.app import app

BAD = """missionlang: 1
name: bad
initial: a
states:
  a:
    behavior: wiat
    transitions:
      - after: -2 s
        to: b
"""


def _bad(tmp_path: Path) -> Path:
    p = tmp_path / "bad.yaml"
    p.write_text(BAD, encoding="utf-8")
    return p


def test_clean_missions_exit_0(runner: CliRunner, in_repo: Path) -> None:
    result = runner.invoke(app, ["validate", "missions/"])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("ok: ")


def test_problems_exit_1_with_caret(runner: CliRunner, tmp_path: Path,
                                    monkeypatch: object) -> None:
    bad = _bad(tmp_path)
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 1
    lines = result.output.splitlines()
    assert f"{bad}:6:15: ML301: unknown behavior 'wiat'" in lines
    assert "    at $.states.a.behavior" in lines
    assert "       6 |     behavior: wiat" in lines
    assert "         |               ^" in lines
    assert any(line.startswith(f"{bad}:8:") and "ML203" in line for line in lines)
    assert any(line.startswith(f"{bad}:9:13: ML300: unknown state 'b'") for line in lines)
    assert lines[-1] == "3 problems in 1 of 1 file"


def test_json_format(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", "--format", "json", str(_bad(tmp_path))])
    assert result.exit_code == 1
    items = json.loads(result.output)
    assert [i["code"] for i in items] == ["ML301", "ML203", "ML300"]
    first = items[0]
    assert set(first) == {"file", "line", "column", "path", "code", "severity", "message",
                          "hint"}
    assert (first["line"], first["column"], first["path"]) == (6, 15, "$.states.a.behavior")
    assert first["severity"] == "error"


def test_json_format_clean_is_an_empty_list(runner: CliRunner, in_repo: Path) -> None:
    result = runner.invoke(app, ["validate", "-f", "json", "missions/preflight.yaml"])
    assert result.exit_code == 0 and json.loads(result.output) == []


def test_github_format(runner: CliRunner, tmp_path: Path) -> None:
    bad = _bad(tmp_path)
    result = runner.invoke(app, ["validate", "--format", "github", str(bad)])
    assert result.exit_code == 1
    lines = result.output.splitlines()
    assert len(lines) == 3
    assert lines[0].startswith(f"::error file={bad},line=6,col=15,title=ML301::unknown behavior")


def test_usage_errors_exit_1_with_the_problem_named(runner: CliRunner, tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text("x: 1\n")
    empty = tmp_path / "empty_dir"
    empty.mkdir()
    for args, message in [
        (["validate", str(tmp_path / "nope.yaml")], "no such file or folder"),
        (["validate"], "Missing argument"),
        (["validate", "--format", "xml", "x"], "'xml' is not one of"),
        (["validate", "--set", "novalue", str(tmp_path)], "expected NAME=VALUE"),
        (["validate", str(empty)], "no .yaml files found"),
        (["run", str(Path(__file__).resolve().parent.parent / "missions/pick_place.yaml"),
          "--world", "nope.yaml"], "no such file: nope.yaml"),
        (["nosuch"], "No such command 'nosuch'"),
        (["run", "--no-such-option", "x.yaml"], "No such option"),
    ]:
        result = runner.invoke(app, args)
        assert result.exit_code == 1, (args, result.output)
        assert message in result.output and "Traceback" not in result.output
        assert "--help' for help" in result.output  # the hint


def test_the_installed_command_exits_1_on_a_usage_error_and_0_for_bare_help(
        tmp_path: Path) -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "missionlang", *args], cwd=tmp_path,
                              capture_output=True, text=True, timeout=60)

    bad = run("run", "nope.yaml")
    assert bad.returncode == 1 and "no such file: nope.yaml" in bad.stderr
    assert "Traceback" not in bad.stderr
    bare = run()  # no arguments: the help, which is not an error
    assert bare.returncode == 0 and "Usage: " in bare.stdout and "Commands" in bare.stdout
    assert bare.stderr == ""


def test_shell_completion_is_offered_and_completes_commands(tmp_path: Path) -> None:
    import os

    help_text = subprocess.run([sys.executable, "-m", "missionlang", "--help"], cwd=tmp_path,
                               capture_output=True, text=True, timeout=60).stdout
    assert "--install-completion" in help_text and "--show-completion" in help_text
    # what the installed bash completion script asks the program: complete "missionlang va"
    env = dict(os.environ, _MISSIONLANG_COMPLETE="complete_bash", COMP_WORDS="missionlang va",
               COMP_CWORD="1")
    script = Path(sys.executable).parent / "missionlang"  # completion keys on the program name
    done = subprocess.run([str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "validate" in done.stdout.split()


def test_folders_are_searched_recursively(runner: CliRunner, tmp_path: Path,
                                          in_repo: Path) -> None:
    result = runner.invoke(app, ["validate", "missions/", str(_bad(tmp_path))])
    assert result.exit_code == 1
    assert result.output.splitlines()[-1].startswith("3 problems in 1 of ")


def test_set_overrides_reach_the_mission(runner: CliRunner, in_repo: Path) -> None:
    ok = runner.invoke(app, ["validate", "missions/preflight.yaml", "--set", "settle=2 s"])
    assert ok.exit_code == 0, ok.output
    bad = runner.invoke(app, ["validate", "missions/preflight.yaml", "--set", "settle=2 m"])
    assert bad.exit_code == 1 and "--set settle=2 m" in bad.output
    out_of_range = runner.invoke(app, ["validate", "missions/preflight.yaml",
                                       "--set", "handover_timeout=1 h"])
    assert out_of_range.exit_code == 1 and "above its maximum" in out_of_range.output


def test_the_installed_command_runs(repo: Path) -> None:
    exe = Path(sys.executable).parent / "missionlang"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "missionlang"]
    proc = subprocess.run([*cmd, "validate", str(repo / "missions")], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr


def test_unwritable_outputs_are_bad_input_and_lose_nothing(tmp_path: Path) -> None:
    """schema -o and test -o: a missing folder, a folder, a full disk (/dev/full) are exit 1
    with the reason, never an internal error; test keeps its report when the write fails."""
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "missionlang", *args], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120)

    scenario = str(Path(__file__).resolve().parents[1] / "scenarios" / "preflight_ready.yaml")
    for args, message in (
            (("schema", "-o", str(tmp_path / "no" / "s.json")), "cannot write"),
            (("test", scenario, "-o", str(tmp_path / "no" / "r.xml")), "no such folder"),
            (("test", scenario, "-o", str(tmp_path)), "is a folder")):
        proc = run(*args)
        assert proc.returncode == 1 and message in proc.stderr, (args, proc.stderr)
        assert "internal error" not in proc.stderr and "Traceback" not in proc.stderr
    if Path("/dev/full").exists():
        proc = run("test", scenario, "-o", "/dev/full")
        assert proc.returncode == 1 and "cannot write /dev/full" in proc.stderr
        assert "PASS preflight_ready" in proc.stdout  # the report is not lost
        proc = run("schema", "-o", "/dev/full")
        assert proc.returncode == 1 and "cannot write /dev/full" in proc.stderr
