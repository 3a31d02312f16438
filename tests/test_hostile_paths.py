"""Hostile paths are bad input, never a hang or an internal error: a device (/dev/zero), a
FIFO, a loop of symbolic links, a NUL byte in a `use:` path, and a summary that cannot be
written (a full disk). Each runs the installed command in a subprocess with a timeout, so a
read that blocks fails the test instead of hanging the suite."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from missionlang.compiler import compile_text
from missionlang.loader import path_problem, read_source

REPO = Path(__file__).resolve().parent.parent


def _cli(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "missionlang", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)


def _fifo(tmp_path: Path) -> Path:
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    return fifo


def _loop(tmp_path: Path) -> Path:
    (tmp_path / "a.yaml").symlink_to(tmp_path / "b.yaml")
    (tmp_path / "b.yaml").symlink_to(tmp_path / "a.yaml")
    return tmp_path / "a.yaml"


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero on this system")
@pytest.mark.parametrize("command", ["validate", "lint", "graph", "run"])
def test_a_device_is_refused(tmp_path: Path, command: str) -> None:
    done = _cli(tmp_path, command, "/dev/zero")
    assert done.returncode == 1, done
    assert "/dev/zero" in done.stderr and "Traceback" not in done.stderr + done.stdout


@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_fifo_is_refused_without_blocking(tmp_path: Path, command: str) -> None:
    fifo = _fifo(tmp_path)
    done = _cli(tmp_path, command, str(fifo))
    assert done.returncode == 1 and "FIFO" in done.stderr, done


@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_symlink_loop_is_named(tmp_path: Path, command: str) -> None:
    loop = _loop(tmp_path)
    done = _cli(tmp_path, command, str(loop))
    assert done.returncode == 1 and "loop of symbolic links" in done.stderr, done


@pytest.mark.parametrize("args", [["validate"], ["lint"], ["graph"], ["run"], ["test"],
                                  ["campaign"], ["campaign", "HOVER", "--world"],
                                  ["graph", "HOVER", "--run"]])
def test_a_name_too_long_for_the_file_system_is_bad_input(tmp_path: Path,
                                                          args: list[str]) -> None:
    """A 5000-character name (ENAMETOOLONG; a larger fuzz campaign found one in a scenario's
    'mission:') is refused with exit 1, as any path that cannot be read."""
    long = "a" * 5000 + ".yaml"
    hover = str(REPO / "missions" / "hover_land.yaml")
    done = _cli(tmp_path, *[hover if a == "HOVER" else a for a in args], long)
    assert done.returncode == 1, done
    assert "internal error" not in done.stderr and "Traceback" not in done.stderr + done.stdout


def test_a_scenario_whose_mission_name_is_too_long_is_located(tmp_path: Path) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text("scenario: 1\nname: s\nmission: " + "a" * 5000 + ".yaml\n"
                        "expect:\n  - {final: success}\n", encoding="utf-8")
    done = _cli(tmp_path, "validate", str(scenario))
    assert done.returncode == 1, done
    out = done.stdout + done.stderr
    assert "s.yaml:3:10: ML307: mission 'aaaa" in out and "cannot be read" in out


def test_the_checks(tmp_path: Path) -> None:
    assert path_problem(REPO / "missions" / "hover_land.yaml") is None
    assert "NUL byte" in (path_problem("a\x00b.yaml") or "")
    assert "a folder" in (path_problem(tmp_path) or "")
    assert path_problem(tmp_path, folder_ok=True) is None
    assert "FIFO" in (path_problem(_fifo(tmp_path)) or "")
    assert "loop" in (path_problem(_loop(tmp_path)) or "")
    assert path_problem(tmp_path / "nope.yaml") == f"no such file: {tmp_path / 'nope.yaml'}"
    text, problems = read_source(Path("/dev/zero"))
    assert text is None and problems[0].code == "ML112"


@pytest.mark.parametrize("target", ["lib\x00x.yaml", "/dev/zero", "FIFO", "LOOP"])
def test_a_hostile_use_path_is_a_located_diagnostic(tmp_path: Path, target: str) -> None:
    if target == "FIFO":
        target = _fifo(tmp_path).name
    elif target == "LOOP":
        target = _loop(tmp_path).name
    text = ("missionlang: 1\nname: m\ninitial: a\nstates:\n"
            f"  a:\n    use: {target!r}\n    transitions:\n      - {{outcome: done, to: b}}\n"
            "  b: {final: success}\n")
    result = compile_text(text, name="m.yaml", base_dir=tmp_path)
    assert not result.ok
    d = result.diagnostics[0]
    assert d.line == 6, d  # the 'use:' line
    assert "Traceback" not in d.message


def test_a_summary_on_a_full_disk_is_exit_1_and_the_report_is_kept(tmp_path: Path) -> None:
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full on this system")
    mission = REPO / "missions" / "hover_land.yaml"
    done = _cli(tmp_path, "run", str(mission), "--summary-json", "/dev/full")
    assert done.returncode == 1, done
    assert "--summary-json: cannot write /dev/full" in done.stderr
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr
    assert "success: reached the final state 'on_ground'" in done.stdout  # nothing lost
