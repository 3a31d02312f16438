"""Hostile values are located diagnostics, never an internal error or a hang: a tick rate no
run could finish, integers beyond float range, a unit that is not text, aliases of a long
string that would multiply memory."""

from __future__ import annotations

from pathlib import Path

import pytest

from missionlang.compiler import compile_text
from missionlang.loader import load_text

BASE = """missionlang: 1
name: m
initial: a
{extra}
states:
  a:
    behavior: hover
    with: {{duration: 1 s}}
    transitions:
      - {{outcome: done, to: b}}
  b: {{final: success}}
"""
HUGE = "1" + "0" * 320


@pytest.mark.parametrize(("extra", "code", "words"), [
    ("rate: 3e9 Hz", "ML306", "at most 1000 Hz"),
    (f"rate: {HUGE} Hz", "ML306", "is too large"),
    ("rate: 0 Hz", "ML306", "must be positive"),
    (f"params: {{h: {{default: {HUGE}}}}}", "ML111", "too large"),
    (f"params: {{h: {{default: 1, max: {HUGE}}}}}", "ML111", "too large"),
    (f"params: {{h: {{default: 0x{'f' * 300}}}}}", "ML111", "too large"),
    ("params: {h: {default: 1 m, unit: {m: 1}}}", "ML306", "a unit is text"),
    ("params: {h: {default: 1 m, unit: [m]}}", "ML306", "a unit is text"),
])
def test_a_hostile_value_is_located(tmp_path: Path, extra: str, code: str, words: str) -> None:
    result = compile_text(BASE.format(extra=extra), name="m.yaml", base_dir=tmp_path)
    assert not result.ok
    d = result.diagnostics[0]
    assert (d.code, d.line) == (code, 4), d
    assert words in d.message


def test_the_rate_bound_admits_the_fast_missions(tmp_path: Path) -> None:
    result = compile_text(BASE.format(extra="rate: 1000 Hz"), name="m.yaml", base_dir=tmp_path)
    assert result.ok and result.mission is not None and result.mission.rate_hz == 1000.0


def test_aliases_of_a_long_string_count_its_length() -> None:
    big = "x" * 500_000
    text = ("missionlang: 1\nname: m\ndescription: &big " + big + "\nlist:\n"
            + "  - *big\n" * 1000 + "initial: a\nstates:\n  a: {final: success}\n")
    loaded = load_text(text, "alias.yaml")
    assert not loaded.ok and loaded.diagnostics[0].code == "ML105"
    # a few aliases of it are fine
    few = ("missionlang: 1\nname: m\ndescription: &big " + big + "\nlist:\n"
           + "  - *big\n" * 3 + "initial: a\nstates:\n  a: {final: success}\n")
    assert load_text(few, "few.yaml").ok
