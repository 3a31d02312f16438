"""Docs stay in step with the code: every diagnostic code has a section in docs/errors.md, and
ARCHITECTURE.md lists every module."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _codes_in_source() -> set[str]:
    codes: set[str] = set()
    for path in (REPO / "src" / "missionlang").rglob("*.py"):
        codes.update(re.findall(r"\"(ML[1-5]\d\d)\"", path.read_text(encoding="utf-8")))
    return codes


def test_every_code_is_documented() -> None:
    text = (REPO / "docs" / "errors.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"^### (ML\d{3})\b", text, re.M))
    codes = _codes_in_source()
    assert codes, "no codes found: the pattern is out of date"
    assert sorted(codes - documented) == []


def test_architecture_lists_every_module() -> None:
    text = (REPO / "ARCHITECTURE.md").read_text(encoding="utf-8")
    modules = [p.relative_to(REPO) for p in (REPO / "src" / "missionlang").rglob("*.py")]
    modules += [p.relative_to(REPO) for p in (REPO / "behaviors").glob("*.py")
                if p.name != "__init__.py"]
    missing = [str(m) for m in modules if f"`{m}`" not in text]
    assert missing == []


def test_behaviors_reference_is_current() -> None:
    """docs/behaviors.md is generated; regenerate it with
    `missionlang behaviors --markdown > docs/behaviors.md`."""
    from missionlang.cli.behaviors_cmd import _describe_safely, markdown_reference
    from missionlang.registry import behaviors

    registry = behaviors()
    expected = markdown_reference([_describe_safely(registry, n) for n in registry.names()])
    path = REPO / "docs" / "behaviors.md"
    assert path.read_text(encoding="utf-8") == expected, (
        "docs/behaviors.md is stale: run `missionlang behaviors --markdown > docs/behaviors.md`")


def test_every_whole_mission_in_the_language_reference_compiles() -> None:
    """The examples of docs/language.md that are whole missions compile (relative paths as
    from missions/), so the reference cannot drift from the language."""
    from missionlang.compiler import compile_text

    text = (REPO / "docs" / "language.md").read_text(encoding="utf-8")
    examples = [b for b in re.findall(r"```yaml\n(.*?)```", text, re.S)
                if b.startswith("missionlang: 1")]
    assert len(examples) >= 30
    broken = []
    for example in examples:
        result = compile_text(example, name="example.yaml", base_dir=REPO / "missions")
        if not result.ok:
            broken.append((example.splitlines()[1], [d.message for d in result.diagnostics]))
    assert broken == []
