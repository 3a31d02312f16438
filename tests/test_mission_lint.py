"""The mission linter (docs/lint-rules.md): every rule fires on its failing example and not on
its passing one (both read from the rules page), counter-example paths, suppression, --strict,
the output formats (SARIF validated against the 2.1.0 schema), and every shipped mission lints
clean."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import pytest
from typer.testing import CliRunner

from missionlang.cli.app import app
from missionlang.compiler import compile_text
from missionlang.lint import RULES, lint_mission

REPO = Path(__file__).resolve().parents[1]
RULES_PAGE = REPO / "docs" / "lint-rules.md"
_BLOCK = re.compile(r"^## (L\d{3})$|^```yaml (fails|passes)\n(.*?)^```$", re.M | re.S)


def _examples() -> list[tuple[str, str, str]]:
    out = []
    code = ""
    for m in _BLOCK.finditer(RULES_PAGE.read_text(encoding="utf-8")):
        if m.group(1):
            code = m.group(1)
        else:
            out.append((code, m.group(2), m.group(3)))
    return out


EXAMPLES = _examples()


def _codes(text: str) -> list[str]:
    result = compile_text(text, name="example.yaml")
    assert result.ok and result.mission is not None, result.diagnostics
    return [d.code for d in lint_mission(result.mission)]


def test_every_rule_has_a_failing_and_a_passing_example() -> None:
    kinds = {(code, kind) for code, kind, _ in EXAMPLES}
    assert kinds == {(code, kind) for code in RULES for kind in ("fails", "passes")}


@pytest.mark.parametrize(("code", "kind", "text"), EXAMPLES,
                         ids=[f"{c}-{k}" for c, k, _ in EXAMPLES])
def test_rule_example(code: str, kind: str, text: str) -> None:
    codes = _codes(text)
    if kind == "fails":
        assert code in codes
    else:
        assert code not in codes, codes


def test_findings_carry_a_path_from_the_initial_state() -> None:
    text = dict(((c, k), t) for c, k, t in EXAMPLES)[("L002", "fails")]
    result = compile_text(text, name="example.yaml")
    assert result.mission is not None
    (finding,) = [d for d in lint_mission(result.mission) if d.code == "L002"]
    assert "state 'stuck' has no way out (path: a → stuck)" in finding.message
    assert finding.line == 9  # where the state 'stuck' is written


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_cli_exit_codes_strict_and_suppression(tmp_path: Path) -> None:
    runner = CliRunner()
    warn_only = dict(((c, k), t) for c, k, t in EXAMPLES)[("L009", "fails")]
    path = _write(tmp_path, warn_only)
    result = runner.invoke(app, ["lint", str(path)])
    assert result.exit_code == 0 and "L009: warning: event 'stop' is never used" in \
        result.output
    assert "0 errors, 1 warning in 1 file" in result.output
    assert runner.invoke(app, ["lint", str(path), "--strict"]).exit_code == 1
    suppressed = warn_only.replace("events: {go: start, stop: never used}",
                                   "events: {go: start, stop: never used}  "
                                   "# missionlang: disable=L009")
    path.write_text(suppressed, encoding="utf-8")
    result = runner.invoke(app, ["lint", str(path), "--strict"])
    assert result.exit_code == 0 and "lint clean" in result.output
    error = dict(((c, k), t) for c, k, t in EXAMPLES)[("L002", "fails")]
    path.write_text(error, encoding="utf-8")
    assert runner.invoke(app, ["lint", str(path)]).exit_code == 1


def test_a_mission_that_does_not_compile_reports_like_validate(tmp_path: Path) -> None:
    path = _write(tmp_path, "missionlang: 1\nname: x\ninitial: nowhere\nstates:\n  a: {}\n")
    result = CliRunner().invoke(app, ["lint", str(path)])
    assert result.exit_code == 1 and "ML300" in result.output
    assert "Traceback" not in result.output


def test_formats_json_github_and_sarif_validates(tmp_path: Path) -> None:
    runner = CliRunner()
    path = _write(tmp_path, dict(((c, k), t) for c, k, t in EXAMPLES)[("L005", "fails")])
    data = json.loads(runner.invoke(app, ["lint", str(path), "-f", "json"]).output)
    assert [d["code"] for d in data] == ["L005"] and data[0]["severity"] == "warning"
    github = runner.invoke(app, ["lint", str(path), "-f", "github"]).output
    assert github.startswith("::warning file=") and "title=L005" in github
    sarif = json.loads(runner.invoke(app, ["lint", str(path), "-f", "sarif"]).output)
    schema = json.loads((REPO / "tests" / "fixtures" / "sarif-schema-2.1.0.json")
                        .read_text(encoding="utf-8"))
    checker = jsonschema.Draft4Validator.FORMAT_CHECKER
    # the 'uri' format is checked only when a URI library is installed (jsonschema's
    # format-nongpl extra, in the test dependencies): without it this test could not fail
    assert "uri" in checker.checkers and not checker.conforms("docs/lint-rules.md#l005", "uri")
    jsonschema.Draft4Validator(schema, format_checker=checker).validate(sarif)
    assert rules_have_absolute_help(sarif)
    (result,) = sarif["runs"][0]["results"]
    assert result["ruleId"] == "L005" and result["level"] == "warning"
    rules = sarif["runs"][0]["tool"]["driver"]["rules"]
    assert rules[result["ruleIndex"]]["id"] == "L005"


def rules_have_absolute_help(sarif: dict) -> bool:
    from urllib.parse import urlparse

    rules = sarif["runs"][0]["tool"]["driver"]["rules"]
    return all(urlparse(r["helpUri"]).scheme == "https" for r in rules)


def test_sarif_artifact_uris_are_uris(tmp_path: Path) -> None:
    folder = tmp_path / "my missions"
    folder.mkdir()
    path = _write(folder, dict(((c, k), t) for c, k, t in EXAMPLES)[("L005", "fails")])
    sarif = json.loads(CliRunner().invoke(app, ["lint", str(path), "-f", "sarif"]).output)
    uri = sarif["runs"][0]["results"][0]["locations"][0]["physicalLocation"][
        "artifactLocation"]["uri"]
    assert uri.startswith("file:///") and "my%20missions" in uri
    checker = jsonschema.Draft4Validator.FORMAT_CHECKER
    assert checker.conforms(uri, "uri-reference")


def test_every_shipped_mission_lints_clean() -> None:
    result = CliRunner().invoke(app, ["lint", str(REPO / "missions"), "--strict"])
    assert result.exit_code == 0, result.output


def test_pre_commit_hooks_run_the_two_commands() -> None:
    import yaml

    hooks = yaml.safe_load((REPO / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))
    by_id = {h["id"]: h for h in hooks}
    assert set(by_id) == {"missionlang-validate", "missionlang-lint"}
    for hook in hooks:
        assert {"id", "name", "entry", "language", "files"} <= set(hook)
        assert re.search(hook["files"], "missions/pick_place.yaml")
        assert not re.search(hook["files"], ".github/workflows/ci.yaml")
        args = hook["entry"].split()[1:]  # what pre-commit runs, on the shipped missions
        result = CliRunner().invoke(app, [*args, str(REPO / "missions" / "preflight.yaml")])
        assert result.exit_code == 0, result.output


def test_a_give_up_target_that_leads_back_is_an_unbounded_loop() -> None:
    text = dict(((c, k), t) for c, k, t in EXAMPLES)[("L005", "passes")]
    looping = text.replace("retry: {max: 3, then: done}", "retry: {max: 3, then: resetting}")
    result = compile_text(looping, name="example.yaml")
    assert result.mission is not None
    (finding,) = [d for d in lint_mission(result.mission) if d.code == "L005"]
    assert "gives up to resetting, which leads back (resetting → trying)" in finding.message


def _lint_codes(text: str) -> list[str]:
    from missionlang.compiler import compile_text
    from missionlang.lint import lint_mission

    result = compile_text(text, name="m.yaml")
    assert result.mission is not None, result.diagnostics
    return [d.code for d in lint_mission(result.mission)]


L013_BASE = """\
missionlang: 1
name: m
variables:
  aborted: false
initial: flying
safe_state: landing
interrupts:
  - event: abort
    to: landing
    except: [landing, on_ground, stopped]
    do: [{set: {aborted: true}}]
states:
  flying:
    transitions:
      - after: 10 s
        to: landing
  landing:
    transitions:
      - when: GUARD for 5 s
        to: on_ground
      - after: 6 s
        to: stopped
  on_ground: {final: success}
  stopped: {final: failure}
"""


@pytest.mark.parametrize(("guard", "flagged"), [
    ("not var.aborted", False),             # the abort is recorded and checked
    ("var.aborted == false", False),
    ("not var.aborted and pose.z < 0.2 m", False),  # one false part is enough
    ("not var.aborted or pose.z < 0.2 m", True),    # the signal part can still hold
    ("pose.z < 0.2 m", True),               # nothing about the abort
])
def test_l013_follows_the_variables_a_safety_path_sets(guard: str, flagged: bool) -> None:
    assert ("L013" in _lint_codes(L013_BASE.replace("GUARD", guard))) is flagged


def test_l013_starts_from_the_values_the_mission_can_have() -> None:
    """A give-up taken before the only transition that sets 'placed' cannot end in a success
    that needs it, but one taken after it can."""
    text = """\
missionlang: 1
name: m
variables:
  placed: false
initial: a
states:
  a:
    transitions:
      - after: 1 s
        to: b
        retry: {max: 1, then: home}
  b:
    transitions:
      - after: 1 s
        to: a
        do: [{set: {placed: true}}]
      - after: 2 s
        to: c
  c:
    transitions:
      - after: 1 s
        to: c
        retry: {max: 1, then: home}
  home:
    transitions:
      - when: var.placed
        to: done
      - after: 1 s
        to: failed
  done: {final: success}
  failed: {final: failure}
"""
    result_codes = _lint_codes(text)
    assert "L013" in result_codes  # b sets placed and leads back to a: a's give-up can succeed
    no_way_back = text.replace("        to: a\n        do: [{set: {placed: true}}]",
                               "        to: c\n        do: [{set: {placed: false}}]")
    assert "L013" not in _lint_codes(no_way_back)


def test_l014_names_the_dropping_states_and_ignore_silences_them(tmp_path: Path) -> None:
    text = dict(((c, k), t) for c, k, t in EXAMPLES)[("L014", "fails")]
    path = _write(tmp_path, text)
    out = CliRunner().invoke(app, ["lint", str(path)]).output
    assert "event 'land' is dropped silently in 2 states: 'flying', 'landing'" in out
    ignored = text.replace("  land: Stop and land.\n",
                           "  land: {description: Stop and land., ignore: [flying, landing]}\n")
    assert "L014" not in CliRunner().invoke(app, ["lint", str(_write(tmp_path, ignored))]).output


def test_an_unknown_state_in_ignore_is_located(tmp_path: Path) -> None:
    text = dict(((c, k), t) for c, k, t in EXAMPLES)[("L014", "passes")].replace(
        "ignore: [landing]", "ignore: [landng]")
    out = CliRunner().invoke(app, ["validate", str(_write(tmp_path, text))]).output
    assert "ML300" in out and "unknown state 'landng'" in out and ":6:" in out


_L016_BASE = """\
missionlang: 1
name: l016_hand_off
initial: climbing
interrupts:
  - when: battery.percent < 20 %
    to: waiting
    except: [waiting, landing, down, stopped]
states:
  climbing:
    behavior: takeoff
    with: {height: 1 m}
    transitions:
      - {outcome: done, to: holding}
      - {outcome: manual, to: stopped}
      - {outcome: not_armed, to: stopped}
      - {outcome: diverged, to: landing}
  holding:
    behavior: hover
    with: {duration: 5 s}
    transitions:
      - {outcome: done, to: landing}
      - {outcome: diverged, to: landing}
  waiting:
    description: Waits for the pilot to take the vehicle down.
    transitions:
      - when: GUARD
        to: stopped
  landing:
    behavior: land
    transitions:
      - {outcome: done, to: down}
      - {outcome: manual, to: stopped}
      - {outcome: not_disarmed, to: stopped}
      - {outcome: diverged, to: stopped}
      - {outcome: tipped, to: stopped}
  down: {final: success}
  stopped: {final: failure}
"""


@pytest.mark.parametrize(("guard", "warns"), [
    ("not autopilot.armed", False),          # the pilot has landed it: motors off
    ("autopilot.armed == false", False),
    ("autopilot.sdk_mode and not autopilot.armed", False),
    ("pose.z < 0.5 m", True),                 # low is not down: still in the air
    ("not autopilot.sdk_mode", False),        # the pilot has it
    ("autopilot.sdk_mode", True),             # still the executive's, and the run ends
])
def test_l016_ends_a_path_where_the_vehicle_is_handed_off(guard: str, warns: bool) -> None:
    codes = _codes(_L016_BASE.replace("GUARD", guard))
    assert ("L016" in codes) is warns, codes


def test_l016_names_the_path_and_a_landing_ends_it() -> None:
    result = compile_text(_L016_BASE.replace("GUARD", "pose.z < 0.5 m"), name="m.yaml")
    assert result.mission is not None
    (finding,) = [d for d in lint_mission(result.mission) if d.code == "L016"]
    assert "interrupt 0 (to 'waiting')" in finding.message
    assert "can end the run in 'stopped' without landing" in finding.message
    assert finding.line == 5  # the interrupt
    # the same edge into a landing first: clean (a failed landing is the last resort's)
    text = _L016_BASE.replace("GUARD", "pose.z < 0.5 m").replace(
        "      - when: pose.z < 0.5 m\n        to: stopped", "      - when: pose.z < 0.5 m\n"
        "        to: landing")
    assert "L016" not in _codes(text)
