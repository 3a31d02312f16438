"""Scenario format 2: times relative to a state's entry or exit (the n-th), 'running' at a
time, expectations on dropped events, plugin faults and commands, injected outcomes,
'start_in' with variables, final_state by path or enclosing composite. Each feature is shown
to pass when it holds and to fail, with the reason, when it does not."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from missionlang.scenario import load_scenario, run_scenario

REPO = Path(__file__).resolve().parent.parent


def write(tmp_path: Path, body: str, mission: str = "missions/preflight.yaml") -> Path:
    (tmp_path / "missions").mkdir(exist_ok=True)
    for f in ("preflight.yaml", "lib/platform_checks.yaml"):
        target = tmp_path / "missions" / f
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text((REPO / "missions" / f).read_text())
    p = tmp_path / "s.yaml"
    p.write_text(f"scenario: 2\nname: t\nmission: {mission}\nadapter: kinematic\n"
                 + textwrap.dedent(body), encoding="utf-8")
    return p


def run(tmp_path: Path, body: str, mission: str = "missions/preflight.yaml") -> list[str]:
    scenario, problems = load_scenario(write(tmp_path, body, mission))
    assert scenario is not None, [f"{d.line}:{d.column} {d.message}" for d in problems]
    return run_scenario(scenario).failures


def problems_of(tmp_path: Path, body: str, mission: str = "missions/preflight.yaml"
                ) -> list[tuple[str, int, int, str]]:
    scenario, problems = load_scenario(write(tmp_path, body, mission))
    assert scenario is None
    return [(d.code, d.line, d.column, d.message) for d in problems]


# On the kinematic adapter preflight reaches waiting_for_go at 1.7 s (SDK mode for 1 s, the
# 0.5 s settle, the checks, the marker for 200 ms).
def test_steps_and_windows_relative_to_an_entry(tmp_path: Path) -> None:
    assert run(tmp_path, """
    timeline:
      - {at: {entered: waiting_for_go, plus: 1 s}, event: go}
    expect:
      - {state: ready, within: [{entered: waiting_for_go, plus: 1 s},
                                {entered: waiting_for_go, plus: 1.05 s}]}
      - {state: ready, never: true, within: [0 s, {entered: waiting_for_go, plus: 0.9 s}]}
      - {active: waiting_for_go, at: {exited: settling, plus: 0.3 s}}
      - {final: success}
    """) == []
    failures = run(tmp_path, """
    timeline:
      - {at: {entered: waiting_for_go, plus: 1 s}, event: go}
    expect:
      - {state: ready, within: [0 s, {entered: waiting_for_go, plus: 0.5 s}]}
    """)
    assert len(failures) == 1 and "it was entered at 2.7 s" in failures[0]


def test_a_relative_step_that_never_comes_fails_the_scenario(tmp_path: Path) -> None:
    failures = run(tmp_path, """
    timeline:
      - {at: 3 s, event: go}
      - {at: {entered: aborted, plus: 1 s}, event: cancel}
    expect:
      - {final: success}
    """)
    assert failures == ["line 8: the timeline step at 1 s after 'aborted' is entered never "
                        "applied: the mission ended at 3 s ('aborted' was never entered)"]
    # A window whose reference never happens cannot hold either.
    failures = run(tmp_path, """
    timeline:
      - {at: 3 s, event: go}
    expect:
      - {state: ready, never: true, within: [{entered: aborted}, 60 s]}
    """)
    assert len(failures) == 1 and "the time 0 s after 'aborted' is entered never came" \
        in failures[0]


def test_the_nth_entry(tmp_path: Path) -> None:
    # The pilot takes the SDK switch back during the checks: checks -> waiting_for_handover
    # (a retry), and settling is entered a second time at 3.5 s.
    body = """
    timeline:
      - {at: 1.6 s, set: {autopilot.sdk_mode: false}, for: 0.4 s}
      - {at: {entered: settling, entry: 2, plus: 0.1 s}, outcome: done}
      - {at: {entered: waiting_for_go, entry: 1, plus: 0.2 s}, event: go}
    expect:
      - {state: settling, count: 2}
      - {state: checks, within: [{entered: settling, entry: 2, plus: 0.1 s},
                                 {entered: settling, entry: 2, plus: 0.12 s}]}
      - {final: success}
    """
    assert run(tmp_path, body) == []
    failures = run(tmp_path, body.replace("entry: 2, plus: 0.1 s}, outcome",
                                          "entry: 3, plus: 0.1 s}, outcome"))
    assert any("entry 3" in f and "never applied" in f for f in failures), failures


def test_running_at_a_time(tmp_path: Path) -> None:
    body = """
    timeline:
      - {at: 4 s, event: go}
    expect:
      - {running: true, at: 3.98 s}
      - {running: false, at: 4 s}
    """
    assert run(tmp_path, body) == []
    failures = run(tmp_path, body.replace("3.98 s", "4 s").replace("false, at: 4 s",
                                                                    "false, at: 3.5 s"))
    assert failures == [
        "line 9: expected the mission is still running at 4 s: it finished at 4 s (success, "
        "state 'ready')",
        "line 10: expected the mission is finished at 3.5 s: it was still running (in "
        "'waiting_for_go')"]


def test_dropped_events(tmp_path: Path) -> None:
    body = """
    timeline:
      - {at: 1.2 s, event: go}    # settling ignores it: dropped
      - {at: 4 s, event: go}
    expect:
      - {unhandled: go, count: 1}
      - {unhandled: go, within: [1.2 s, 1.2 s]}
      - {unhandled: true, never: true, within: [2 s, 60 s]}
      - {unhandled: cancel, never: true}
    """
    assert run(tmp_path, body) == []
    failures = run(tmp_path, body.replace("count: 1", "never: true"))
    assert failures == ["line 10: expected event 'go' is dropped unhandled never: 'go' was "
                        "dropped 1 time (at 1.2 s)"]


FAULTY = """\
missionlang: 1
name: faulty
rate: 50 Hz
initial: hold
safe_state: stopped
variables:
  tries: 0
  ok: false
states:
  hold:
    enter:
      - arm_power: false
      - release
    transitions:
      - when: var.tries >= 2 and var.ok
        to: done
      - after: 1 s
        to: waiting
  waiting:
    behavior: wait
    with: {duration: 5 s}
    transitions:
      - outcome: done
        to: done
  done:
    final: success
  stopped:
    final: failure
"""


def test_commands_faults_outcomes_and_start_in(tmp_path: Path) -> None:
    (tmp_path / "missions").mkdir(exist_ok=True)
    (tmp_path / "missions" / "faulty.yaml").write_text(FAULTY)
    body = """
    timeline:
      - {at: {entered: waiting, plus: 0.5 s}, outcome: done}
    expect:
      - {command: gripper, value: release, count: 1}
      - {command: gripper, value: engage, never: true}
      - {command: arm_power, count: 1}
      - {fault: command, in: hold, never: true}
      - {fault: true, never: true}
      - {state: done, within: [1.5 s, 1.5 s]}
    """
    assert run(tmp_path, body, "missions/faulty.yaml") == []
    failures = run(tmp_path, body.replace("value: release, count: 1", "value: engage")
                   .replace("{command: arm_power, count: 1}", "{command: arm_power, count: 2}"),
                   "missions/faulty.yaml")
    assert failures == [
        "line 9: expected command 'gripper' = 'engage' is sent at least once: it was sent 0 "
        "times (sent with 'release')",
        "line 11: expected command 'arm_power' is sent 2 times: it was sent 1 time (at 0 s)"]
    # Started in hold with the variables a later phase would have: done at once.
    assert run(tmp_path, """
    start_in: hold
    vars: {tries: 2, ok: true}
    expect:
      - {state: done, within: [0 s, 0 s]}
      - {sequence: [hold, done]}
    """, "missions/faulty.yaml") == []


def test_start_in_a_nested_state_enters_its_ancestors(tmp_path: Path) -> None:
    assert run(tmp_path, """
    start_in: checks.camera
    timeline:
      - {at: 1 s, event: go}
    expect:
      - {sequence: [checks, checks.camera, checks.passed, waiting_for_go, ready]}
      - {state: waiting_for_handover, never: true}
      - {final: success}
    """) == []


def test_final_state_by_path_or_enclosing_composite(tmp_path: Path) -> None:
    body = """
    until: 1.6 s
    expect:
      - {final_state: checks.camera}
      - {final_state: checks}
      - {final_state: camera}
    """
    assert run(tmp_path, body) == []
    failures = run(tmp_path, body.rstrip(" ") + "      - {final_state: checks.battery}\n")
    assert failures == ["line 11: expected the mission ends in state 'checks.battery': it "
                        "ended in state 'checks.camera' (timeout)"]


@pytest.mark.parametrize(("body", "code", "line", "column", "text"), [
    ("expect:\n  - {active: ready}\n", "ML204", 6, 5, "'active' needs 'at'"),
    ("expect:\n  - {running: true, within: [0 s, 1 s]}\n", "ML204", 6, 21,
     "'within' does not go with 'running'"),
    ("expect:\n  - {unhandled: gooo}\n", "ML304", 6, 17, "declares no event 'gooo'"),
    ("expect:\n  - {fault: stepp}\n", "ML204", 6, 13, "no plugin fault 'stepp'"),
    ("expect:\n  - {unhandled: go, never: true, count: 2}\n", "ML204", 6, 34,
     "'count' and 'never' together"),
    ("vars: {nope: 1}\nexpect:\n  - {final: success}\n", "ML317", 5, 8, "no variable 'nope'"),
    ("start_in: chcks\nexpect:\n  - {final: success}\n", "ML300", 5, 11, "no state 'chcks'"),
    ("timeline:\n  - {at: {entered: redy}, event: go}\nexpect:\n  - {final: success}\n",
     "ML300", 6, 20, "no state 'redy'"),
    ("timeline:\n  - {at: 1 s, outcome: finished, in: settling}\nexpect:\n"
     "  - {final: success}\n", "ML303", 6, 24, "has no outcome 'finished'"),
    ("timeline:\n  - {at: 1 s, outcome: done}\nexpect:\n  - {final: success}\n", "ML204", 6,
     24, "needs the state whose behavior ends"),
    ("timeline:\n  - {at: 1 s, outcome: done, in: checks.battery}\nexpect:\n"
     "  - {final: success}\n", "ML303", 6, 24, "runs no behavior"),
    ("timeline:\n  - {at: 1 s, event: go, until: 2 s, for: 1 s}\nexpect:\n"
     "  - {final: success}\n", "ML2", 6, 5, ""),
])
def test_bad_format_2_scenarios_are_diagnosed(tmp_path: Path, body: str, code: str,
                                              line: int, column: int, text: str) -> None:
    found = problems_of(tmp_path, body)
    assert found[0][:3] == (found[0][0], line, column) and found[0][0].startswith(code), found
    assert text in found[0][3], found


def test_version_1_files_keep_their_meaning() -> None:
    # Every shipped scenario still says 'scenario: 1' and runs as before (test_scenarios.py);
    # the format-2 keys are additions, so a version-1 file may use them too.
    texts = [p.read_text() for p in sorted((REPO / "scenarios").glob("*.yaml"))]
    assert any("scenario: 1" in t for t in texts)


def test_a_success_the_world_contradicts_never_passes() -> None:
    """'final: success' fails a run whose reported success the adapter's ground truth
    contradicts (a false success), and 'task:' checks the ground truth itself."""
    from missionlang.scenario.judge import judge
    from missionlang.scenario.model import Expectation, ScenarioResult
    from missionlang.scenario.run import Record

    def result(truth: dict[str, object]) -> ScenarioResult:
        return ScenarioResult("t", "t.yaml", True, outcome="success", final_state="done",
                              truth=truth)

    success = Expectation("final", line=3, final="success")
    done, not_done = Expectation("task", 4, task="done"), Expectation("task", 5, task="not_done")
    record = Record()
    short = result({"packages": 3, "packages_on_slots": 2})
    problem = judge(success, 0, record, short, ("done",))
    assert problem is not None and "2 of 3 packages on their slots (a false success)" in problem
    assert "2 of 3" in (judge(done, 1, record, short, ("done",)) or "")
    assert judge(not_done, 2, record, short, ("done",)) is None
    full = result({"packages": 3, "packages_on_slots": 3})
    assert judge(success, 0, record, full, ("done",)) is None
    assert judge(done, 1, record, full, ("done",)) is None
    nothing = result({})  # the replay adapter, or a mission with no task: final as before
    assert judge(success, 0, record, nothing, ("done",)) is None
    assert "no ground truth" in (judge(done, 1, record, nothing, ("done",)) or "")


def test_the_ground_truth_judges_only_the_missions_task(tmp_path: Path) -> None:
    """preflight in the shelf world places nothing: the packages on the table are not its
    task, so its success stands, and 'task:' says that no ground truth judges it."""
    failures = run(tmp_path, """
    timeline:
      - {at: {entered: waiting_for_go, plus: 1 s}, event: go}
    expect:
      - {final: success}
      - {task: done}
    """)
    assert len(failures) == 1 and "no ground truth judges this mission's task" in failures[0]


def test_a_task_expectation_is_checked_by_the_schema(tmp_path: Path) -> None:
    found = problems_of(tmp_path, """
    expect:
      - {task: finished}
    """)
    assert found and found[0][0].startswith("ML2") and "finished" in found[0][3]

