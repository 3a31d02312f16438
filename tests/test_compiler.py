"""The compiler: data → frozen IR, with every rule the schema cannot express."""

from __future__ import annotations

import dataclasses
import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

from missionlang import ir
from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    params_object,
    quantity_param,
)
from missionlang.compiler import CompileResult, compile_file, compile_text
from missionlang.registry import BEHAVIOR_GROUP, Registry, _check_behavior_class
from missionlang.signals import SignalSpec, SignalType


class Servo(Behavior):
    name = "servo"
    summary = "test double: visual servo"
    params_schema = params_object({
        "target": {"type": "string", "enum": ["package", "shelf"], "description": "marker"},
        "distance": quantity_param("m", "standoff", default="30 cm", minimum=0.0, maximum=2.0),
        "yaw": quantity_param("rad", "heading", default=0.0),
        "speed": quantity_param("m/s", "approach speed", default=0.3, exclusive_minimum=0.0),
    }, required=["target"])
    success_outcomes = ("reached",)
    failure_outcomes = ("lost",)
    publishes = (SignalSpec("servo.error", SignalType.FLOAT, "m", "distance to goal",
                            "behavior:servo"),)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


class Idle(Behavior):
    name = "idle"
    summary = "test double: does nothing"
    params_schema = params_object({})

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        return None

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


@pytest.fixture
def registry() -> Registry[type[Behavior]]:
    reg: Registry[type[Behavior]] = Registry(BEHAVIOR_GROUP, "behavior", _check_behavior_class,
                                             discover=False)
    reg.register(Servo)
    reg.register(Idle)
    return reg


HEADER = "missionlang: 1\nname: t\n"


def build(body: str, registry: Registry[type[Behavior]], *, base: Path | None = None,
          overrides: dict[str, str] | None = None) -> CompileResult:
    return compile_text(HEADER + textwrap.dedent(body), name="t.yaml", base_dir=base or ".",
                        registry=registry, overrides=overrides)


def ok(body: str, registry: Registry[type[Behavior]], **kw: Any) -> ir.Mission:
    result = build(body, registry, **kw)
    assert result.ok, "\n".join(f"{d.line}:{d.column} {d.code} {d.message}"
                                for d in result.diagnostics)
    assert result.mission is not None
    return result.mission


def problems(body: str, registry: Registry[type[Behavior]], **kw: Any) -> list[tuple[str, str]]:
    result = build(body, registry, **kw)
    assert not result.ok
    return [(d.code, d.message) for d in result.diagnostics]


PICK = """
params:
  standoff: 40 cm
  grip_timeout: 20 s
  tries: 3
events: {pick: operator asks for a pick}
initial: hovering
safe_state: hovering
interrupts:
  - when: battery.percent < 25
    to: landing
    except: [landing]
states:
  hovering:
    behavior: idle
    transitions:
      - event: pick
        to: pre_pick
  pre_pick:
    behavior: servo
    with: {target: package, distance: $standoff, yaw: 90 deg}
    enter: [{log: approaching}]
    transitions:
      - outcome: reached
        when: servo.error < 2 cm
        to: hovering
      - outcome: lost
        to: hovering
        recovery: true
        retry: {max: $tries, then: landing}
      - after: $grip_timeout
        to: hovering
  landing:
    final: success
"""


def test_ir_holds_si_values_and_resolved_names(registry: Registry[type[Behavior]]) -> None:
    m = ok(PICK, registry)
    pre = m.state("pre_pick")
    assert pre.params == {"target": "package", "distance": pytest.approx(0.4),
                          "yaw": pytest.approx(1.5707963267948966), "speed": 0.3}
    assert pre.outcomes == ("reached", "lost", "error")
    assert pre.failure_outcomes == ("lost", "error")
    reached, lost, timeout = pre.transitions
    assert reached.trigger is ir.TriggerKind.OUTCOME and reached.guard is not None
    assert lost.recovery and lost.retry == ir.Retry(3, "landing")
    assert timeout.trigger is ir.TriggerKind.AFTER and timeout.after_s == 20.0
    assert m.interrupts[0].except_states == frozenset({"landing"})
    assert m.params["standoff"].value == pytest.approx(0.4) and m.params["standoff"].unit == "m"
    assert m.rate_hz == 50.0
    assert "servo.error" in m.signals_used and "battery.percent" in m.signals_used
    assert m.events.keys() == {"pick", "abort"}
    assert pre.enter[0].name == "log" and pre.enter[0].args == "approaching"


def test_ir_is_frozen(registry: Registry[type[Behavior]]) -> None:
    m = ok(PICK, registry)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.initial = "x"  # type: ignore[misc]
    with pytest.raises(TypeError):
        m.states["x"] = m.states["hovering"]  # type: ignore[index]
    with pytest.raises(TypeError):
        m.state("pre_pick").params["distance"] = 1.0  # type: ignore[index]


def test_guard_compiles_to_a_callable(registry: Registry[type[Behavior]]) -> None:
    m = ok(PICK, registry)
    guard = m.interrupts[0].guard
    assert guard is not None

    class Env:
        def __init__(self, percent: float):
            self.signals = {"battery.percent": percent}
            self.active_states: frozenset[str] = frozenset()

    assert guard.evaluate(Env(20.0)) is True
    assert guard.evaluate(Env(80.0)) is False


def test_cli_overrides_are_converted_and_checked(registry: Registry[type[Behavior]]) -> None:
    m = ok(PICK, registry, overrides={"standoff": "25cm", "grip_timeout": "15s", "tries": "5"})
    assert m.params["standoff"].value == pytest.approx(0.25) and m.params["standoff"].overridden
    assert m.state("pre_pick").params["distance"] == pytest.approx(0.25)
    assert m.state("pre_pick").transitions[2].after_s == 15.0
    assert m.state("pre_pick").transitions[1].retry == ir.Retry(5, "landing")
    bad = problems(PICK, registry, overrides={"grip_timeout": "3 m"})
    assert bad[0][0] == "ML306" and "--set grip_timeout=3 m" in bad[0][1]
    assert problems(PICK, registry, overrides={"grip_timout": "3 s"})[0][0] == "ML305"


def test_long_form_params_check_unit_and_range(registry: Registry[type[Behavior]]) -> None:
    body = """
    params:
      t: {default: 20 s, unit: s, min: 1 s, max: 60 s, description: timeout}
    initial: a
    states:
      a:
        transitions:
          - after: $t
            to: a
    """
    m = ok(body, registry)
    assert m.params["t"].value == 20.0 and m.params["t"].description == "timeout"
    assert problems(body, registry, overrides={"t": "2 min"})[0][0] == "ML305"
    assert problems(body.replace("default: 20 s", "default: 20 m"), registry)[0][0] == "ML306"


def test_behavior_params_are_validated(registry: Registry[type[Behavior]]) -> None:
    base = PICK.replace("{target: package, distance: $standoff, yaw: 90 deg}", "{W}")
    cases = {
        "target: tree": "ML302",
        "target: package, distance: 3 m": "ML302",
        "target: package, distance: 3 s": "ML306",
        "target: package, speed: 0": "ML302",
        "target: package, colour: red": "ML302",
        "distance: 1 m": "ML302",
    }
    for with_text, code in cases.items():
        found = problems(base.replace("{W}", "{" + with_text + "}"), registry)
        assert [c for c, _ in found] == [code], (with_text, found)


def test_unknown_behavior_suggests(registry: Registry[type[Behavior]]) -> None:
    found = build(PICK.replace("behavior: servo", "behavior: serv"), registry)
    d = found.diagnostics[0]
    assert d.code == "ML301" and "did you mean 'servo'" in (d.hint or "")


def test_outcomes_events_and_states_are_checked(registry: Registry[type[Behavior]]) -> None:
    assert problems(PICK.replace("outcome: lost", "outcome: gone"), registry)[0][0] == "ML303"
    assert problems(PICK.replace("event: pick", "event: pik"), registry)[0][0] == "ML304"
    assert problems(PICK.replace("then: landing", "then: land"), registry)[0][0] == "ML300"
    assert problems(PICK.replace("except: [landing]", "except: [lnd]"), registry)[0][0] == \
        "ML300"


def test_error_outcome_is_always_possible(registry: Registry[type[Behavior]]) -> None:
    ok(PICK.replace("outcome: lost", "outcome: error"), registry)


def test_all_problems_of_a_file_are_collected(registry: Registry[type[Behavior]]) -> None:
    broken = (PICK.replace("outcome: lost", "outcome: gone")
              .replace("event: pick", "event: pik")
              .replace("battery.percent < 25", "battery.percnt < 25")
              .replace("then: landing", "then: lnd"))
    codes = sorted(c for c, _ in problems(broken, registry))
    assert codes == ["ML300", "ML303", "ML304", "ML401"]


def test_schema_problems_do_not_hide_semantic_ones(registry: Registry[type[Behavior]]) -> None:
    broken = (PICK.replace("event: pick\n", "event: pick\n        after: 1 s\n")
              .replace("behavior: idle", "behavior: idel"))
    codes = sorted(c for c, _ in problems(broken, registry))
    assert codes == ["ML204", "ML301"]


def test_composite_states_and_qualified_names(registry: Registry[type[Behavior]]) -> None:
    body = """
    initial: outer
    states:
      outer:
        initial: first
        transitions:
          - outcome: done
            to: end
          - after: 30 s
            to: end
        states:
          first:
            transitions:
              - after: 1 s
                to: second
          second:
            transitions:
              - when: in_state(outer.second) and pose.z > 1 m
                to: finished
          finished:
            final: success
      end:
        final: success
    """
    m = ok(body, registry)
    outer = m.state("outer")
    assert outer.kind is ir.StateKind.COMPOSITE
    assert outer.children == ("outer.first", "outer.second", "outer.finished")
    assert outer.initial == "outer.first" and outer.outcomes == ("done",)
    assert m.state("outer.first").transitions[0].target == "outer.second"
    assert m.state("outer.second").transitions[0].guard.states == frozenset({"outer.second"})
    assert m.leaf_of("outer") == "outer.first"
    assert m.ancestors("outer.second") == ("outer.second", "outer")
    assert problems(body.replace("initial: first", "initial: frist"), registry)[0][0] == "ML300"
    assert problems(body.replace("outcome: done", "outcome: failed"), registry)[0][0] == "ML303"


def test_ambiguous_short_names_need_a_path(registry: Registry[type[Behavior]]) -> None:
    body = """
    initial: a
    states:
      a:
        initial: x
        states: {x: {final: success}}
        transitions: [{outcome: done, to: b}]
      b:
        initial: x
        states: {x: {final: success}}
        transitions: [{outcome: done, to: c}]
      c:
        transitions: [{after: 1 s, to: x}]
    """
    assert problems(body, registry)[0][0] == "ML312"
    ok(body.replace("to: x}", "to: a.x}"), registry)
    in_guard = body.replace("{after: 1 s, to: x}", "{when: in_state(x), to: a}")
    assert problems(in_guard, registry)[0] == (
        "ML312", "in guard: 'x' is ambiguous in in_state(): it names 'a.x', 'b.x'")


def write(root: Path, rel: str, text: str) -> Path:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


SUB = """
missionlang: 1
name: grab
params:
  standoff: 30 cm
events: {retry_grab: try again}
initial: approach
states:
  approach:
    behavior: servo
    with: {target: package, distance: $standoff}
    transitions:
      - outcome: reached
        to: got_it
      - outcome: lost
        to: gave_up
  got_it:
    final: success
  gave_up:
    final: failure
"""


def test_use_binds_a_sub_mission(tmp_path: Path, registry: Registry[type[Behavior]]) -> None:
    write(tmp_path, "lib/grab.yaml", SUB)
    root = write(tmp_path, "main.yaml", HEADER + textwrap.dedent("""
    initial: grab
    states:
      grab:
        use: lib/grab.yaml
        with: {standoff: 50 cm}
        transitions:
          - outcome: done
            to: end
          - outcome: failed
            to: grab
            recovery: true
            retry: {max: 2, then: end}
          - event: retry_grab
            to: grab
      end:
        final: success
    """))
    result = compile_file(root, registry=registry)
    assert result.ok, [d.message for d in result.diagnostics]
    m = result.mission
    assert m is not None
    grab = m.state("grab")
    assert grab.kind is ir.StateKind.COMPOSITE and grab.used_file is not None
    assert grab.initial == "grab.approach" and grab.outcomes == ("done", "failed")
    assert m.state("grab.approach").params["distance"] == pytest.approx(0.5)
    assert m.state("grab.approach").transitions[0].target == "grab.got_it"
    assert len(m.files) == 2 and "retry_grab" in m.events
    # A binding to a param the sub-mission does not have, or of the wrong dimension.
    bad = root.read_text().replace("{standoff: 50 cm}", "{stand_off: 50 cm}")
    root.write_text(bad)
    assert compile_file(root, registry=registry).diagnostics[0].code == "ML305"
    root.write_text(bad.replace("{stand_off: 50 cm}", "{standoff: 5 s}"))
    assert compile_file(root, registry=registry).diagnostics[0].code == "ML306"


@pytest.mark.parametrize(("use", "code"), [
    ("lib/missing.yaml", "ML307"),
    ("../outside.yaml", "ML308"),
    ("../../etc/passwd", "ML308"),
    ("main.yaml", "ML309"),
])
def test_use_paths_are_contained(tmp_path: Path, registry: Registry[type[Behavior]],
                                 use: str, code: str) -> None:
    (tmp_path.parent / "outside.yaml").write_text(SUB)
    root = write(tmp_path, "main.yaml", HEADER + f"initial: s\nstates:\n  s:\n    use: {use}\n")
    result = compile_file(root, registry=registry)
    assert [d.code for d in result.diagnostics] == [code]


def test_use_cycle_through_two_files(tmp_path: Path, registry: Registry[type[Behavior]],
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    cyc = HEADER + "initial: s\nstates:\n  s:\n    use: {other}\n"
    write(tmp_path, "a.yaml", cyc.format(other="b.yaml"))
    write(tmp_path, "b.yaml", cyc.format(other="a.yaml"))
    monkeypatch.chdir(tmp_path)
    result = compile_file(tmp_path / "a.yaml", registry=registry)
    assert [d.code for d in result.diagnostics] == ["ML309"]
    assert "a.yaml -> b.yaml -> a.yaml" in result.diagnostics[0].message


def test_sub_mission_cannot_set_root_only_keys(tmp_path: Path,
                                               registry: Registry[type[Behavior]]) -> None:
    write(tmp_path, "lib/grab.yaml", SUB.replace("initial: approach",
                                                 "initial: approach\nsafe_state: gave_up"))
    root = write(tmp_path, "main.yaml", HEADER + "initial: g\nstates:\n  g:\n    use: "
                 "lib/grab.yaml\n")
    assert [d.code for d in compile_file(root, registry=registry).diagnostics] == ["ML310"]


def test_actions_are_checked(registry: Registry[type[Behavior]]) -> None:
    base = PICK.replace("enter: [{log: approaching}]", "enter: [A]")
    ok(base.replace("[A]", "[{emit: pick}]"), registry)
    for action, code in (("[{emit: nothing}]", "ML304"), ("[beep]", "ML315"),
                         ("[{release: now}]", "ML315"), ("[log]", "ML315"),
                         ("[{log: [1]}]", "ML315")):
        assert problems(base.replace("[A]", action), registry)[0][0] == code, action


def test_behavior_signals_need_the_behavior(registry: Registry[type[Behavior]]) -> None:
    body = """
    initial: a
    states:
      a:
        transitions:
          - when: servo.error < 1 cm
            to: a
    """
    assert problems(body, registry)[0][0] == "ML401"


def test_rate_and_world(tmp_path: Path, registry: Registry[type[Behavior]]) -> None:
    body = "rate: 100 Hz\ninitial: a\nstates:\n  a: {final: success}\n"
    assert ok(body, registry).rate_hz == 100.0
    assert problems(body.replace("100 Hz", "100 m"), registry)[0][0] == "ML306"
    (tmp_path / "w.yaml").write_text("x: 1\n")
    m = ok(body + "world: w.yaml\n", registry, base=tmp_path)
    assert m.world == str((tmp_path / "w.yaml").resolve())
    assert problems(body + "world: nope.yaml\n", registry, base=tmp_path)[0][0] == "ML307"


def test_binding_a_param_to_a_param_keeps_its_unit(tmp_path: Path,
                                                   registry: Registry[type[Behavior]]) -> None:
    write(tmp_path, "lib/grab.yaml", SUB)
    main = HEADER + textwrap.dedent("""
    params: {near: 20 cm, wait_time: 2 s}
    initial: g
    states:
      g:
        use: lib/grab.yaml
        with: {standoff: $near}
    """)
    root = write(tmp_path, "main.yaml", main)
    result = compile_file(root, registry=registry)
    assert result.ok and result.mission is not None
    assert result.mission.state("g.approach").params["distance"] == pytest.approx(0.2)
    root.write_text(main.replace("$near", "$wait_time"))
    result = compile_file(root, registry=registry)
    assert [d.code for d in result.diagnostics] == ["ML306"]
    assert "'$wait_time' is a duration (s)" in result.diagnostics[0].message


def test_long_form_unit_scales_bare_numbers(registry: Registry[type[Behavior]]) -> None:
    body = """
    params:
      gap: {default: 5, unit: cm, min: 1, max: 20}
    initial: a
    states:
      a:
        behavior: servo
        with: {target: package, distance: $gap}
    """
    m = ok(body, registry)
    assert m.params["gap"].value == pytest.approx(0.05) and m.params["gap"].unit == "m"
    assert ok(body, registry, overrides={"gap": "12"}).params["gap"].value == pytest.approx(0.12)
    assert problems(body, registry, overrides={"gap": "25"})[0][0] == "ML305"
    assert problems(body.replace("max: 20", "max: $gap"), registry)[0][0] == "ML305"


def test_empty_override_is_named(registry: Registry[type[Behavior]]) -> None:
    found = problems(PICK, registry, overrides={"standoff": ""})
    assert found == [("ML305", "--set standoff=: no value given")]


def test_final_state_runs_nothing(registry: Registry[type[Behavior]]) -> None:
    body = "initial: a\nstates:\n  a:\n    final: success\n    behavior: idle\n"
    assert problems(body, registry) == [("ML205", "final state 'a' cannot have 'behavior'")]


def test_a_null_state_gives_one_clear_problem(registry: Registry[type[Behavior]]) -> None:
    body = "initial: a\nstates:\n  a:\n  b: {final: success}\n"
    assert [c for c, _ in problems(body, registry)] == ["ML203"]
