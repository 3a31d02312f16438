"""The schema: valid Draft 2020-12, versioned, tied to the compiler's vocabulary, printable,
composable with behaviors' params, and shipped inside the package."""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator
from typer.testing import CliRunner

from missionlang import compiler
from missionlang.cli.app import app
from missionlang.resources import resource_dir, schema_path, worlds_dir
from missionlang.schema import compose_with_behaviors, mission_schema

REPO = Path(__file__).resolve().parent.parent
SCHEMA_FILE = REPO / "schemas" / "mission.schema.json"


def _defs() -> dict[str, Any]:
    return mission_schema()["$defs"]


def test_schema_is_valid_draft_2020_12() -> None:
    schema = mission_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)


def test_schema_id_is_versioned() -> None:
    assert re.search(r"mission:1\.\d+$", mission_schema()["$id"])


def test_package_ships_the_default_world() -> None:
    from missionlang.adapters.sim import DEFAULT_WORLD

    assert (worlds_dir() / "table_shelf.yaml").is_file() and DEFAULT_WORLD.is_file()


def test_package_ships_the_schema_file() -> None:
    # installed from a wheel the copy is package data, in a checkout the file itself
    shipped = schema_path("mission.schema.json")
    assert json.loads(shipped.read_text("utf-8")) == json.loads(SCHEMA_FILE.read_text("utf-8"))


def test_resources_come_from_the_package_or_else_the_checkout() -> None:
    packaged = Path(str(resources.files("missionlang"))) / "schemas"
    where = schema_path("mission.schema.json").parent
    assert where == (packaged if packaged.is_dir() else REPO / "schemas")
    with pytest.raises(KeyError):
        resource_dir("nothing")


@pytest.mark.parametrize(
    ("vocabulary", "schema_keys"),
    [
        (compiler.MISSION_KEYS, lambda: mission_schema()["properties"]),
        (compiler.STATE_KEYS, lambda: _defs()["state"]["properties"]),
        (compiler.TRANSITION_KEYS, lambda: _defs()["transition"]["properties"]),
        (compiler.INTERRUPT_KEYS, lambda: _defs()["interrupt"]["properties"]),
        (compiler.RETRY_KEYS, lambda: _defs()["retry"]["properties"]),
        (compiler.PARAM_LONG_KEYS, lambda: _defs()["param"]["anyOf"][0]["properties"]),
        (compiler.FINAL_KINDS, lambda: _defs()["state"]["properties"]["final"]["enum"]),
    ],
    ids=["mission", "state", "transition", "interrupt", "retry", "param", "final"],
)
def test_schema_and_compiler_share_one_vocabulary(vocabulary: frozenset[str],
                                                  schema_keys: Any) -> None:
    assert set(schema_keys()) == set(vocabulary)


def test_triggers_in_schema_match_compiler() -> None:
    branches = _defs()["transition"]["anyOf"]
    triggers = {b["required"][0] for b in branches}
    assert triggers == {k.value for k in compiler.ir.TriggerKind}


def test_schema_command_prints_the_file(runner: CliRunner) -> None:
    result = runner.invoke(app, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.output) == json.loads(SCHEMA_FILE.read_text("utf-8"))


def test_schema_with_behaviors_checks_with_blocks(runner: CliRunner, tmp_path: Path) -> None:
    out = tmp_path / "composed.json"
    result = runner.invoke(app, ["schema", "--with-behaviors", "-o", str(out)])
    assert result.exit_code == 0, result.output
    composed = json.loads(out.read_text("utf-8"))
    Draft202012Validator.check_schema(composed)
    assert "wait" in composed["$defs"]["state"]["properties"]["behavior"]["enum"]
    validator = Draft202012Validator(composed)
    good = {"missionlang": 1, "name": "m", "initial": "a",
            "states": {"a": {"behavior": "wait", "with": {"duration": "2 s"}}}}
    assert not list(validator.iter_errors(good))
    for bad_with in ({"duration": "2 s", "speed": 1}, {"duration": [1]}, {"duration": -1}):
        bad = json.loads(json.dumps(good))
        bad["states"]["a"]["with"] = bad_with
        assert list(validator.iter_errors(bad)), bad_with
    unknown = json.loads(json.dumps(good))
    unknown["states"]["a"]["behavior"] = "wiat"
    assert list(validator.iter_errors(unknown))


def test_compose_is_a_union_discriminated_on_behavior() -> None:
    composed = compose_with_behaviors({
        "alpha": {"type": "object", "properties": {"x": {"type": "number"}},
                  "additionalProperties": False},
        "beta": {"type": "object", "properties": {"y": {"type": "string"}},
                 "additionalProperties": False},
    })
    v = Draft202012Validator(composed)

    def mission(behavior: str, params: dict[str, Any]) -> dict[str, Any]:
        return {"missionlang": 1, "name": "m", "initial": "a",
                "states": {"a": {"behavior": behavior, "with": params}}}

    assert not list(v.iter_errors(mission("alpha", {"x": 1})))
    assert not list(v.iter_errors(mission("beta", {"y": "t"})))
    assert list(v.iter_errors(mission("alpha", {"y": "t"})))
    assert list(v.iter_errors(mission("beta", {"x": 1})))
    # The plain schema stays untouched by composition.
    assert "behavior_params" not in mission_schema()["$defs"]


def test_the_fast_check_does_not_take_true_for_the_version_1() -> None:
    """fastjsonschema before 2.22.1 took true for const 1: the floor in pyproject.toml."""
    from missionlang.schema import is_valid_fast

    good = {"missionlang": 1, "name": "m", "initial": "a", "states": {"a": {"final": "success"}}}
    assert is_valid_fast(good)
    assert not is_valid_fast({**good, "missionlang": True})
