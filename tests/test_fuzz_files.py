"""Property (fixed seed, a few hundred examples a run): the shipped missions, scenarios and
worlds, mutated structurally — a key deleted, duplicated or retargeted, a value retyped, huge
numbers, unicode, deep nesting, odd guard tokens, a `use:` of itself — go through `validate`,
`lint` and (when they still compile) a short run on the kinematic adapter without an internal
error: every problem is a located diagnostic and exit code 1."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from missionlang.cli.app import app

REPO = Path(__file__).resolve().parent.parent
FILES = sorted([*(REPO / "missions").glob("*.yaml"), *(REPO / "missions" / "lib").glob("*.yaml"),
                *(REPO / "missions" / "worlds").glob("*.yaml"),
                *(REPO / "scenarios").glob("*.yaml")])
DATA = {p: yaml.safe_load(p.read_text(encoding="utf-8")) for p in FILES}

ODD = [
    None, True, 0, -1, 10**400, -(10**30), 1e308, 3.5, "", " ", "\u00e9\u00e8\u4e2d\U0001f681",
    "\u202e", "a" * 5000, "$nope", "$", "1e999 s", "5 parsecs", "-0 s", "nan", "inf m",
    "pose.z > > 1 m", "not not", "((((((((((", "pose.z > 1 m for -1 s", "var.", "__class__",
    "in_state(", "abs(", "1 m +", "to", "outcome", "lib/launch.yaml", "../../../etc/passwd",
    "/dev/zero", "\x00", {}, [], {"a": {"b": {"c": {"d": [[[[[[1]]]]]]}}}}, [None, {}],
    {"uniform": [3, 1]}, {"normal": {"mean": 1}}, [[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]],
]


def _paths(tree: Any, here: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [here]
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _paths(v, (*here, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += _paths(v, (*here, i))
    return out


def _get(tree: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        tree = tree[k]
    return tree


@st.composite
def mutations(draw: st.DrawFn) -> tuple[Path, Any]:
    path = draw(st.sampled_from(FILES))
    tree = copy.deepcopy(DATA[path])
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(_paths(tree)))
        if not where:
            continue
        parent, key = _get(tree, where[:-1]), where[-1]
        op = draw(st.sampled_from(["delete", "retype", "duplicate", "retarget", "self_use"]))
        if op == "delete":
            del parent[key]
        elif op == "retype":
            parent[key] = copy.deepcopy(draw(st.sampled_from(ODD)))
        elif op == "duplicate" and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(parent[key]))
        elif op == "duplicate" and isinstance(parent, dict):
            parent[f"{key}_2" if isinstance(key, str) else key] = copy.deepcopy(parent[key])
        elif op == "retarget" and isinstance(parent, dict):
            names = [k for p in _paths(tree) for k in p if isinstance(k, str)]
            parent[key] = draw(st.sampled_from(names or ["x"]))
        elif op == "self_use" and isinstance(parent, dict):
            parent["use"] = path.name  # a sub-mission that uses its own file
    return path, tree


def _place(tmp: Path, original: Path, tree: Any) -> Path:
    """The mutated file where the original sits relative to its neighbours (lib/, worlds/,
    ../missions), so its relative paths still resolve."""
    for folder in ("missions", "scenarios"):
        if not (tmp / folder).exists():
            shutil.copytree(REPO / folder, tmp / folder)
    target = tmp / original.relative_to(REPO)
    target.write_text(yaml.safe_dump(tree, allow_unicode=True, sort_keys=False),
                      encoding="utf-8")
    return target


@seed(20261222)
@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(mutations())
def test_mutated_files_never_reach_an_internal_error(tmp_path_factory: Any,
                                                     case: tuple[Path, Any]) -> None:
    original, tree = case
    tmp = tmp_path_factory.mktemp("fuzz")
    target = _place(tmp, original, tree)
    runner = CliRunner()
    for command in (["validate", str(target)], ["lint", str(target)]):
        result = runner.invoke(app, command, catch_exceptions=True)
        assert result.exit_code in (0, 1), (command, result.output, result.exception)
        assert "internal error" not in result.output, (command, result.output)
        assert result.exception is None or isinstance(result.exception, SystemExit), \
            (command, result.output, result.exception)
    if original.parent.name in ("missions", "lib"):  # a mission: fly it briefly too
        run = runner.invoke(app, ["run", str(target), "--adapter", "kinematic", "--until",
                                  "2 s", "-q"], catch_exceptions=True)
        assert run.exit_code in (0, 1), (run.output, run.exception)
        assert "internal error" not in run.output
