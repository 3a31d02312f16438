"""Golden error messages: every bad-input case gives exactly its expected output, exit code 1.

Each tests/errors/<case>.yaml sits beside <case>.expected.txt. Cases too large or too odd to
commit (a 50 MB file, 10,000 levels of nesting, an alias bomb) are generated here into a temporary
folder; their expected output is committed all the same. Error messages are interface: a change
to one shows up here word for word. To rewrite the expected files after a deliberate change, run
``MISSIONLANG_REGEN_GOLDEN=1 pytest tests/test_errors_golden.py`` and review the diff.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app

ERRORS = Path(__file__).resolve().parent / "errors"
REGEN = bool(os.environ.get("MISSIONLANG_REGEN_GOLDEN"))


def _billion_laughs() -> bytes:
    lines = ["missionlang: 1", "name: lol", "initial: a", 'l0: &l0 ["lol"]']
    for i in range(1, 10):
        refs = ", ".join([f"*l{i - 1}"] * 10)
        lines.append(f"l{i}: &l{i} [{refs}]")
    lines.append("states: {a: {final: success}}")
    return ("\n".join(lines) + "\n").encode()


def _huge_file() -> bytes:
    head = b"missionlang: 1\nname: huge\ninitial: a\nstates: {a: {final: success}}\n"
    filler = b"# " + b"x" * 97 + b"\n"
    return head + filler * (50 * 1024 * 1024 // len(filler))


def _deep_nesting() -> bytes:
    return b"missionlang: 1\nname: deep\nx: " + b"[" * 10_000 + b"]" * 10_000 + b"\n"


GENERATED: dict[str, Callable[[], bytes]] = {
    "billion_laughs": _billion_laughs,
    "file_50mb": _huge_file,
    "nesting_10000": _deep_nesting,
}

CASES = sorted(p.stem for p in ERRORS.glob("*.yaml"))


def _check(runner: CliRunner, arg: str, expected_file: Path) -> None:
    result = runner.invoke(app, ["validate", arg])
    output = result.output
    assert "Traceback" not in output
    assert result.exception is None or isinstance(result.exception, SystemExit), output
    assert result.exit_code == 1, output
    if REGEN:
        expected_file.write_text(output, encoding="utf-8")
    assert expected_file.exists(), f"no {expected_file.name}: MISSIONLANG_REGEN_GOLDEN=1"
    assert output == expected_file.read_text(encoding="utf-8")
    problems = [line for line in output.splitlines()
                if ": ML" in line and not line.startswith(" ")]
    assert problems, "every case reports at least one coded problem"
    for line in problems:
        # file:line:column: CODE: message (whole-file problems have no line).
        head = line.split(": ML")[0]
        assert head.count(":") in (0, 2), line


@pytest.mark.parametrize("case", CASES)
def test_committed_case(case: str, runner: CliRunner, in_repo: Path) -> None:
    _check(runner, f"tests/errors/{case}.yaml", ERRORS / f"{case}.expected.txt")


@pytest.mark.parametrize("case", sorted(GENERATED))
def test_generated_case(case: str, runner: CliRunner, tmp_path: Path,
                        monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / f"{case}.yaml").write_bytes(GENERATED[case]())
    monkeypatch.chdir(tmp_path)
    _check(runner, f"{case}.yaml", ERRORS / f"{case}.expected.txt")


def test_enough_cases() -> None:
    assert len(CASES) + len(GENERATED) >= 40
