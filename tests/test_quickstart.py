"""The README quickstart and .ci/run say the same two commands."""

from __future__ import annotations

import re
from pathlib import Path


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
