"""graphviz's ``dot`` for the tests that render pictures: skipped with the reason where it is
not installed (the README's quickstart installs only Python packages), a failure where
MISSIONLANG_REQUIRE_DOT is set (.ci/run sets it, so CI renders every picture for real)."""

from __future__ import annotations

import os
import shutil

import pytest

MISSING = "graphviz's dot not found: apt-get install graphviz"
REQUIRE_VARIABLE = "MISSIONLANG_REQUIRE_DOT"


def require_dot() -> str:
    """The path of ``dot``; skips the calling test when there is none, or fails it when
    MISSIONLANG_REQUIRE_DOT is set to anything but '' or '0'."""
    exe = shutil.which("dot")
    if exe:
        return exe
    if os.environ.get(REQUIRE_VARIABLE, "") not in ("", "0"):
        pytest.fail(f"{MISSING} ({REQUIRE_VARIABLE} is set, so this is not skipped)")
    pytest.skip(MISSING)
