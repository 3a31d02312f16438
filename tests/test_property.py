"""Property: whatever text it is given, validation returns diagnostics and never raises."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from missionlang.compiler import compile_text
from missionlang.diagnostics import Diagnostic

REPO = Path(__file__).resolve().parent.parent
MISSIONS = sorted((REPO / "missions").rglob("*.yaml"))
SEEDS = [p.read_text(encoding="utf-8") for p in MISSIONS]
LINES = [line for text in SEEDS for line in text.splitlines()]

FRAGMENTS = [
    "{", "}", "[", "]", ":", "- ", "&a ", "*a", "!!python/object:os.system ", "$x", "$settle",
    "5 parsecs", "-3 s", ".nan", "yes", "on", "\t", "'", '"', "#", "---", "~", "null", "0",
    "to: nowhere", "outcome: done", "event: go", "after: 1 s", "when: pose.z >", "retry: {max: 0}",
    "behavior: wait", "use: lib/platform_checks.yaml", "use: ../../etc/passwd", "final: success",
    "states: {}", "initial: x", "__import__('os')", "in_state(", "for 1 s", "\u00e9", "\x00",
]

KEYS = ["missionlang", "name", "initial", "states", "safe_state", "interrupts", "params",
        "events", "behavior", "with", "use", "transitions", "to", "event", "outcome", "when",
        "after", "retry", "max", "then", "final", "enter", "exit", "do", "except", "rate",
        "duration", "log", "emit", "a", "b", "x"]

SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-5, 5), st.floats(-10, 10, allow_nan=False),
    st.sampled_from(["a", "b", "x", "wait", "done", "success", "failure", "500 ms", "5 parsecs",
                     "$x", "battery.percent < 25", "pose.z > 2 N", "not", "1 +", "go",
                     "lib/platform_checks.yaml", "in_state(a)", "abs(pose.z) < 1 m for 1 s"]),
)
TREES = st.recursive(
    SCALARS,
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.dictionaries(st.sampled_from(KEYS), children, max_size=5)),
    max_leaves=30,
)


def _assert_diagnostics_only(text: str) -> None:
    result = compile_text(text, name="fuzz.yaml", base_dir=REPO / "missions")
    assert all(isinstance(d, Diagnostic) for d in result.diagnostics)
    assert result.ok == (result.mission is not None)
    for d in result.diagnostics:
        assert d.code.startswith("ML") and d.message


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=300))
def test_random_text(text: str) -> None:
    _assert_diagnostics_only(text)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.sampled_from(SEEDS), data=st.data())
def test_mutated_missions(seed: str, data: Any) -> None:
    lines = seed.splitlines()
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["delete", "duplicate", "insert", "replace", "splice"]))
        i = data.draw(st.integers(0, max(0, len(lines) - 1)))
        if op == "delete" and lines:
            del lines[i]
        elif op == "duplicate" and lines:
            lines.insert(i, lines[i])
        elif op == "insert":
            lines.insert(i, data.draw(st.sampled_from(LINES)))
        elif op == "replace" and lines:
            lines[i] = data.draw(st.sampled_from(LINES))
        elif lines:
            line = lines[i]
            at = data.draw(st.integers(0, len(line)))
            lines[i] = line[:at] + data.draw(st.sampled_from(FRAGMENTS)) + line[at:]
    _assert_diagnostics_only("\n".join(lines) + "\n")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tree=st.dictionaries(st.sampled_from(KEYS), TREES, max_size=8))
def test_random_structures(tree: dict[str, Any]) -> None:
    base: dict[str, Any] = {"missionlang": 1, "name": "fuzz", "initial": "a",
                            "states": {"a": {"final": "success"}}}
    base.update(tree)
    _assert_diagnostics_only(yaml.safe_dump(base, allow_unicode=True))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tree=st.dictionaries(st.sampled_from(KEYS), TREES, max_size=8))
def test_fast_schema_check_agrees_with_jsonschema(tree: dict[str, Any]) -> None:
    from missionlang.schema import _validator, is_valid_fast

    base: dict[str, Any] = {"missionlang": 1, "name": "fuzz", "initial": "a",
                            "states": {"a": {"final": "success"}}}
    base.update(tree)
    data = yaml.safe_load(yaml.safe_dump(base))  # plain JSON-like data, as the loader gives
    assert is_valid_fast(data) == (next(_validator().iter_errors(data), None) is None)


def test_fast_schema_check_agrees_on_every_shipped_and_golden_file() -> None:
    from missionlang.loader import load_file
    from missionlang.schema import _validator, is_valid_fast

    files = [*MISSIONS, *sorted((REPO / "tests" / "errors").glob("*.yaml"))]
    checked = 0
    for path in files:
        loaded = load_file(path)
        if not loaded.ok:
            continue
        checked += 1
        assert is_valid_fast(loaded.data) == (
            next(_validator().iter_errors(loaded.data), None) is None), path
    assert checked > 60
