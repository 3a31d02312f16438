"""``missionlang validate`` stays light: it imports none of the heavy libraries."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HEAVY = ("casadi", "cv2", "pymunk", "matplotlib", "numpy", "scipy")


def test_validate_imports_no_heavy_module(repo: Path) -> None:
    code = (
        "import sys, json\n"
        "from missionlang.cli.app import app\n"
        "try:\n"
        f"    app(['validate', {str(repo / 'missions')!r}])\n"
        "except SystemExit as e:\n"
        "    code = e.code\n"
        f"print(json.dumps([code, sorted(m for m in {HEAVY!r} if m in sys.modules)]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    code, loaded = json.loads(proc.stdout.strip().splitlines()[-1])
    assert code == 0, proc.stdout + proc.stderr
    assert loaded == []
