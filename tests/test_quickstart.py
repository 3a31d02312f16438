"""The README quickstart and .ci/run say the same two commands."""

from __future__ import annotations

import re
from pathlib import Path

import pytest


def _readme_commands(repo: Path) -> list[str]:
    text = (repo / "README.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- quickstart:begin -->\s*```sh\n(.*?)```\s*<!-- quickstart:end -->",
                      text, re.S)
    assert block, "README.md needs a quickstart block between the markers"
    return [line.strip() for line in block.group(1).splitlines() if line.strip()]


def _ci_commands(repo: Path) -> list[str]:
    text = (repo / ".ci" / "run").read_text(encoding="utf-8")
    block = re.search(r"# quickstart:begin\n(.*?)# quickstart:end", text, re.S)
    assert block, ".ci/run needs the quickstart block between the markers"
    return [line.strip() for line in block.group(1).splitlines() if line.strip()]


def test_readme_has_two_commands(repo: Path) -> None:
    commands = _readme_commands(repo)
    assert len(commands) == 2
    install, tests = commands
    assert "pip install" in install and "missionlang " in install
    assert "pytest" in tests


def test_ci_runs_exactly_the_readme_commands(repo: Path) -> None:
    assert _ci_commands(repo) == _readme_commands(repo)


def test_ci_makes_a_fresh_venv(repo: Path) -> None:
    text = (repo / ".ci" / "run").read_text(encoding="utf-8")
    assert "set -euo pipefail" in text
    assert text.index("rm -rf .venv") < text.index("python3 -m venv .venv")


def test_ci_requires_dot_before_the_tests(repo: Path) -> None:
    text = (repo / ".ci" / "run").read_text(encoding="utf-8")
    assert "apt-get install -y --no-install-recommends graphviz" in text
    assert text.index("export MISSIONLANG_REQUIRE_DOT=1") < text.index("python -m pytest")


def test_a_missing_dot_skips_here_and_fails_in_ci(pytester: pytest.Pytester,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """The helper the picture tests use, run as pytest runs it, with no dot on PATH."""
    pytester.syspathinsert(str(Path(__file__).parent))
    pytester.makepyfile(test_picture="""
        from _graphviz import require_dot

        def test_needs_dot():
            require_dot()
    """)
    monkeypatch.setenv("PATH", str(pytester.path))  # no dot here
    monkeypatch.delenv("MISSIONLANG_REQUIRE_DOT", raising=False)
    skipped = pytester.runpytest_inprocess("-rs")
    skipped.assert_outcomes(skipped=1)
    skipped.stdout.fnmatch_lines(["*graphviz's dot not found: apt-get install graphviz*"])
    monkeypatch.setenv("MISSIONLANG_REQUIRE_DOT", "1")
    failed = pytester.runpytest_inprocess()
    failed.assert_outcomes(failed=1)
    failed.stdout.fnmatch_lines(["*MISSIONLANG_REQUIRE_DOT is set*"])
