"""Shared fixtures: the repository root, a CLI runner, and a scratch behavior registry."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

REPO = Path(__file__).resolve().parent.parent

pytest_plugins = ["pytester"]  # tests of the test helpers run pytest on small test files


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.fixture
def in_repo(monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run with the repository root as working directory (paths in output are relative)."""
    monkeypatch.chdir(REPO)
    return REPO
