"""One test per rule of docs/semantics.md (S1 ... S24), on small missions and scripted behaviors."""

from __future__ import annotations

import math
import re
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
    StopReason,
    params_object,
    quantity_param,
)
from missionlang.compiler import compile_text
from missionlang.interpreter import MAX_CHAIN, Interpreter, TickResult
from missionlang.registry import BEHAVIOR_GROUP, Registry, _check_behavior_class
from missionlang.signals import SignalSpec, SignalType

DOCS = Path(__file__).resolve().parent.parent / "docs" / "semantics.md"
LIFECYCLE: list[tuple[str, str, str]] = []  # (state, call, detail)


class Script(Behavior):
    """Returns ``outcome`` once ``after`` has passed since start; commands x = time in state."""

    name = "script"
    summary = "test double"
    params_schema = params_object({
        "after": quantity_param("s", "when to finish", default=math.inf),
        "outcome": {"type": "string", "default": "done", "description": "what to return"},
    })
    success_outcomes = ("done", "reached")
    failure_outcomes = ("lost",)
    publishes = (SignalSpec("script.progress", SignalType.FLOAT, "s", "time running",
                            "behavior:script"),)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.t0 = t
        self.params = params
        LIFECYCLE.append((ctx.state, "start", ""))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        elapsed = t - self.t0
        if elapsed >= self.params["after"]:
            return StepResult(self.params["outcome"], {"x": elapsed})
        return StepResult(Status.RUNNING, {"x": elapsed}, {"script.progress": elapsed})

    def stop(self, reason: StopReason) -> None:
        LIFECYCLE.append(("?", "stop", reason.value))


class Faulty(Behavior):
    name = "faulty"
    summary = "misbehaves on purpose"
    params_schema = params_object({"mode": {"type": "string", "description": "how"}},
                                  required=["mode"])
    success_outcomes = ("done",)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.mode = params["mode"]
        LIFECYCLE.append((ctx.state, "start", self.mode))
        if self.mode == "raise_start":
            raise RuntimeError("boom in start")

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        mode = self.mode
        if mode == "raise_step":
            raise ValueError("boom in step")
        if mode == "none_result":
            return None  # type: ignore[return-value]
        if mode == "nan":
            return StepResult(Status.RUNNING, {"thrust": float("nan")})
        if mode == "bad_outcome":
            return StepResult("exploded")
        if mode == "bad_commands":
            return StepResult(Status.RUNNING, [1, 2])  # type: ignore[arg-type]
        if mode == "raise_stop":
            return StepResult("done")
        return StepResult(Status.RUNNING)

    def stop(self, reason: StopReason) -> None:
        LIFECYCLE.append(("?", "stop", reason.value))
        if self.mode == "raise_stop":
            raise RuntimeError("boom in stop")


@pytest.fixture
def registry() -> Registry[type[Behavior]]:
    reg: Registry[type[Behavior]] = Registry(BEHAVIOR_GROUP, "behavior", _check_behavior_class,
                                             discover=False)
    reg.register(Script)
    reg.register(Faulty)
    LIFECYCLE.clear()
    return reg


class Run:
    """Drives an interpreter at 10 Hz and keeps what happened."""

    def __init__(self, body: str, registry: Registry[type[Behavior]], **signals: Any):
        text = "missionlang: 1\nname: t\nevents: {go: g, other: o, ping: p}\n" + \
            textwrap.dedent(body)
        result = compile_text(text, name="t.yaml", registry=registry)
        assert result.ok, [f"{d.line}:{d.column} {d.message}" for d in result.diagnostics]
        assert result.mission is not None
        self.mission: ir.Mission = result.mission
        self.interp = Interpreter(self.mission, registry=registry)
        self.signals: dict[str, Any] = {"pose.z": 0.0, "battery.percent": 100.0, **signals}
        self.results: list[TickResult] = [self.interp.start(0.0, self.signals)]
        self.k = 0

    def tick(self, *events: str, **signals: Any) -> TickResult:
        self.k += 1
        self.signals.update(signals)
        result = self.interp.tick(self.k / 10, self.signals, events)
        self.results.append(result)
        return result

    def until(self, k: int, **signals: Any) -> None:
        while self.k < k:
            self.tick(**signals)

    @property
    def leaf(self) -> str:
        return self.interp.leaf

    def trace(self) -> list[tuple[float, str, str, str]]:
        return [(round(tr.t, 3), tr.source, tr.target, tr.trigger)
                for r in self.results for tr in r.transitions]


def test_every_rule_has_a_test() -> None:
    rules = set(re.findall(r"^\*\*S(\d+) ", DOCS.read_text(encoding="utf-8"), re.M))
    tests = {m.group(1) for name in globals() if (m := re.match(r"test_s(\d+)_", name))}
    assert rules and rules == tests


# ---------------------------------------------------------------------------------- S1, S2
CHAIN = """
initial: a
states:
  a:
    transitions:
      - when: pose.z > 1 m
        to: b
  b:
    behavior: script
    with: {after: 0.3 s}
    transitions:
      - outcome: done
        to: c
  c:
    transitions:
      - event: go
        to: a
"""


def test_s1_same_inputs_same_trace(registry: Registry[type[Behavior]]) -> None:
    def once() -> list[tuple[float, str, str, str]]:
        run = Run(CHAIN, registry)
        for k in range(1, 40):
            run.tick(*(["go"] if k % 9 == 0 else []), **{"pose.z": 2.0 if k % 5 else 0.0})
        return run.trace()

    first = once()
    assert len(first) > 5 and first == once()


def test_s2_start_enters_initial_children_and_chains(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: outer
    states:
      outer:
        initial: inner
        enter: [{log: outer}]
        states:
          inner:
            enter: [{log: inner}]
            transitions:
              - when: pose.z < 1 m
                to: second
          second:
            behavior: script
    """, registry)
    start = run.results[0]
    assert start.logs == (("outer", "outer"), ("outer.inner", "inner"))
    assert start.active == ("outer", "outer.second")
    assert [tr.target for tr in start.transitions] == ["outer.second"]
    assert LIFECYCLE == [("outer.second", "start", "")]


# ---------------------------------------------------------------------------------- S3, S4
ORDER = """
initial: outer
interrupts:
  - when: battery.percent < 20 %
    to: low
    except: [low]
states:
  outer:
    initial: inner
    transitions:
      - when: pose.z > 1 m
        to: by_outer
    states:
      inner:
        transitions:
          - when: pose.z > 1 m
            to: by_inner_first
          - when: pose.z > 1 m
            to: by_inner_second
  by_outer: {}
  by_inner_first: {}
  by_inner_second: {}
  low: {}
"""


def test_s3_interrupts_then_innermost_then_document_order(
        registry: Registry[type[Behavior]]) -> None:
    run = Run(ORDER, registry)
    run.tick(**{"pose.z": 2.0})
    assert run.leaf == "by_inner_first"
    run = Run(ORDER, registry)
    run.tick(**{"pose.z": 2.0, "battery.percent": 10.0})
    assert run.leaf == "low"
    assert run.results[-1].transitions[0].trigger == "interrupt"


def test_s4_except_suspends_an_interrupt(registry: Registry[type[Behavior]]) -> None:
    body = ORDER.replace("except: [low]", "except: [outer]")
    run = Run(body, registry)
    run.tick(**{"battery.percent": 10.0})
    assert run.leaf == "outer.inner"  # 'inner' is a child of an excepted state
    result = run.tick(**{"pose.z": 2.0})
    # Once 'outer' is left the interrupt applies again, in the same tick (S10).
    assert [tr.target for tr in result.transitions] == ["by_inner_first", "low"]
    assert run.tick().transitions == ()  # and not again while its target is active


# ---------------------------------------------------------------------------------- S5, S6
EVENTS = """
initial: a
states:
  a:
    transitions:
      - event: go
        when: pose.z > 1 m
        to: b
  b:
    transitions:
      - event: go
        to: c
  c: {}
"""


def test_s5_events_are_consumed_and_unhandled_ones_dropped(
        registry: Registry[type[Behavior]]) -> None:
    run = Run(EVENTS, registry, **{"pose.z": 2.0})
    result = run.tick("go", "other")
    assert run.leaf == "b"
    assert result.unhandled_events == ("other",)
    assert result.faults == ()
    result = run.tick("go", "go")  # two occurrences: one moves b → c, one is left over
    assert run.leaf == "c" and result.unhandled_events == ("go",)
    assert run.tick().unhandled_events == ()  # dropped, not carried over


def test_s5_events_are_offered_first_in_first_out(registry: Registry[type[Behavior]]) -> None:
    body = """
    initial: a
    states:
      a:
        transitions:
          - event: other      # first in the list, but 'go' came first
            to: c
          - event: go
            to: b
      b:
        transitions:
          - when: "t >= 0"    # eventless: runs to completion before the next event
            to: b2
      b2:
        transitions:
          - event: other
            to: d
      c: {}
      d: {}
    """
    run = Run(body, registry)
    result = run.tick("go", "other")
    assert [(tr.source, tr.target, tr.trigger) for tr in result.transitions] == [
        ("a", "b", "event"), ("b", "b2", "when"), ("b2", "d", "event")]
    assert result.unhandled_events == ()
    run = Run(body, registry)
    result = run.tick("other", "go")  # 'other' first: a → c, then 'go' finds nothing in c
    assert run.leaf == "c" and result.unhandled_events == ("go",)


def test_s5_emitted_events_come_before_external_ones(registry: Registry[type[Behavior]]
                                                     ) -> None:
    run = Run("""
    initial: a
    states:
      a:
        enter:
          - emit: ping
        transitions:
          - event: go
            to: by_go
          - event: ping
            to: by_ping
      by_go: {}
      by_ping: {}
    """, registry)
    result = run.tick("go")  # ping, emitted at the start, is offered before the operator's go
    assert run.leaf == "by_ping" and result.unhandled_events == ("go",)


def test_s5_unhandled_events_are_reported_in_order(registry: Registry[type[Behavior]]) -> None:
    run = Run(EVENTS, registry)
    result = run.tick("other", "ping", "go", "other")
    assert run.leaf == "a"  # pose.z is 0: 'go' is not taken either
    assert result.unhandled_events == ("other", "ping", "go", "other")
    many = tuple(["other"] * (MAX_CHAIN + 5))
    result = run.tick(*many)  # events nothing takes do not count towards the chain bound
    assert result.faults == () and result.unhandled_events == many


def test_s6_when_guards_an_event(registry: Registry[type[Behavior]]) -> None:
    run = Run(EVENTS, registry)
    result = run.tick("go")
    assert run.leaf == "a" and result.unhandled_events == ("go",)
    run.tick("go", **{"pose.z": 2.0})
    assert run.leaf == "b"


# ---------------------------------------------------------------------------------- S7, S8
def test_s7_after_counts_time_in_the_holding_state(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: outer
    states:
      outer:
        initial: x
        transitions:
          - after: 1 s
            to: timed_out
        states:
          x:
            transitions:
              - after: 0.3 s
                to: y
          y:
            transitions:
              - after: 0.3 s
                to: x
      timed_out: {}
    """, registry)
    run.until(9)
    assert run.leaf.startswith("outer.")
    run.tick()
    assert run.leaf == "timed_out" and run.k == 10
    assert [t for t, *_ in run.trace()][:2] == [0.3, 0.6]


def test_s8_for_needs_the_guard_held_at_every_tick(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - when: pose.z > 1 m for 0.5 s
            to: b
      b: {}
    """, registry)
    run.until(3, **{"pose.z": 2.0})  # held from t=0.1 to 0.3
    run.tick(**{"pose.z": 0.0})  # broken at 0.4: the hold restarts
    run.until(9, **{"pose.z": 2.0})  # held again from 0.5
    assert run.leaf == "a"
    run.tick()
    assert run.leaf == "b" and run.k == 10


# ---------------------------------------------------------------------------------- S9
def test_s9_exit_inner_to_outer_then_do_then_enter_outer_to_inner(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: p
    states:
      p:
        initial: q
        exit: [{log: exit p}]
        states:
          q:
            behavior: script
            exit: [{log: exit q}]
            transitions:
              - when: pose.z > 1 m
                to: r
                do: [{log: do}]
              - event: go
                to: q
      r:
        initial: s
        enter: [{log: enter r}]
        states:
          s:
            enter: [{log: enter s}]
            behavior: script
    """, registry)
    result = run.tick("go")  # a self-transition leaves and re-enters q, not p
    assert [text for _, text in result.logs] == ["exit q"]
    assert [call for _, call, _ in LIFECYCLE] == ["start", "stop", "start"]
    result = run.tick(**{"pose.z": 2.0})
    assert result.logs == (("p.q", "exit q"), ("p", "exit p"), ("p.q", "do"), ("r", "enter r"),
                           ("r.s", "enter s"))
    assert LIFECYCLE[-2:] == [("?", "stop", "preempted"), ("r.s", "start", "")]
    assert run.interp.active == ("r", "r.s")


# ---------------------------------------------------------------------------------- S10
def test_s10_chains_are_bounded(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    safe_state: safe
    states:
      a:
        transitions:
          - when: pose.z > 1 m
            to: b
      b:
        transitions:
          - when: pose.z > 1 m
            to: a
      safe: {}
    """, registry)
    result = run.tick(**{"pose.z": 0.5})
    assert result.transitions == ()
    result = run.tick(**{"pose.z": 2.0})
    assert run.leaf == "safe"
    assert [f.where for f in result.faults] == ["chain"]
    assert len(result.transitions) == MAX_CHAIN + 1


# ---------------------------------------------------------------------------------- S11, S12
OUTCOMES = """
initial: work
safe_state: safe
states:
  work:
    behavior: script
    with: {after: 0.3 s, outcome: OUT}
    transitions:
      - outcome: done
        to: next
  next: {}
  safe: {}
"""


def test_s11_outcome_transitions_fire_in_the_same_tick(
        registry: Registry[type[Behavior]]) -> None:
    run = Run(OUTCOMES.replace("OUT", "done"), registry)
    first = run.tick()
    assert first.commands == {"x": pytest.approx(0.1)}
    run.until(2)
    result = run.tick()
    assert result.outcomes == (("work", "done"),)
    assert [tr.target for tr in result.transitions] == ["next"]
    assert result.commands == {}  # the behavior's state is no longer active
    assert LIFECYCLE[-1] == ("?", "stop", "outcome")


def test_s12_unhandled_failure_goes_to_safe_state_success_is_dropped(
        registry: Registry[type[Behavior]]) -> None:
    run = Run(OUTCOMES.replace("OUT", "lost"), registry)
    run.until(3)
    assert run.leaf == "safe"
    assert run.results[-1].transitions[0].trigger == "unhandled_failure"
    run = Run(OUTCOMES.replace("OUT", "reached"), registry)
    run.until(6)
    assert run.leaf == "work" and run.trace() == []
    assert run.results[-1].commands == {}  # finished behaviors are not stepped again


# ---------------------------------------------------------------------------------- S13
FAULTY = """
initial: f
safe_state: safe
states:
  f:
    behavior: faulty
    with: {mode: MODE}
    transitions:
      - outcome: done
        to: next
  next: {}
  safe: {}
"""


@pytest.mark.parametrize(("mode", "where", "leaf"), [
    ("raise_start", "start", "safe"),
    ("raise_step", "step", "safe"),
    ("none_result", "result", "safe"),
    ("nan", "commands", "safe"),
    ("bad_outcome", "result", "safe"),
    ("bad_commands", "commands", "safe"),
    ("raise_stop", "stop", "next"),
])
def test_s13_plugin_faults_become_error(registry: Registry[type[Behavior]], mode: str,
                                        where: str, leaf: str) -> None:
    run = Run(FAULTY.replace("MODE", mode), registry)
    run.until(2)
    faults = [f for r in run.results for f in r.faults]
    assert [f.where for f in faults] == [where]
    assert run.leaf == leaf
    assert all(not r.commands for r in run.results)
    if where != "stop":
        assert ("f", "error") in [o for r in run.results for o in r.outcomes]


def test_s13_a_guard_that_fails_is_false_and_reported_once(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - when: estimator.contact_force > 2 N
            to: b
          - after: 0.5 s
            to: b
      b: {}
    """, registry)
    run.until(4)
    faults = [f for r in run.results for f in r.faults]
    assert len(faults) == 1 and "estimator.contact_force" in faults[0].message
    run.until(5)
    assert run.leaf == "b"


# ---------------------------------------------------------------------------------- S14, S15
COMPOSITE = """
initial: job
safe_state: safe
states:
  job:
    initial: step
    transitions:
      - outcome: done
        to: finished
    states:
      step:
        transitions:
          - event: go
            to: ok
          - event: other
            to: bad
      ok: {final: success}
      bad: {final: failure}
  finished: {final: success}
  safe: {final: failure}
"""


def test_s14_a_final_child_completes_its_composite(registry: Registry[type[Behavior]]) -> None:
    run = Run(COMPOSITE, registry)
    result = run.tick("go")
    assert ("job", "done") in result.outcomes
    assert run.leaf == "finished"
    run = Run(COMPOSITE, registry)
    result = run.tick("other")
    assert ("job", "failed") in result.outcomes
    assert run.leaf == "safe" and result.transitions[-1].trigger == "unhandled_failure"


def test_s15_a_top_level_final_ends_the_mission(registry: Registry[type[Behavior]]) -> None:
    run = Run(COMPOSITE, registry)
    result = run.tick("go")
    assert result.finished is ir.FinalKind.SUCCESS
    later = run.tick("go")
    assert later.finished is ir.FinalKind.SUCCESS
    assert later.transitions == () and later.unhandled_events == ("go",)
    run = Run(COMPOSITE, registry)
    assert run.tick("other").finished is ir.FinalKind.FAILURE


# ---------------------------------------------------------------------------------- S16
RETRY = """
initial: pick
states:
  pick:
    transitions:
      - event: go
        to: reset
        recovery: true
        retry: {max: 2, then: give_up}
      - event: other
        to: elsewhere
  reset:
    transitions:
      - after: 0 s
        to: pick
  elsewhere:
    transitions:
      - event: go
        to: pick
  give_up: {}
"""


def test_s16_retry_counts_consecutive_firings(registry: Registry[type[Behavior]]) -> None:
    run = Run(RETRY, registry)
    run.tick("go")
    run.tick("go")
    assert run.leaf == "pick"
    result = run.tick("go")
    assert run.leaf == "give_up" and result.transitions[0].retry_exhausted
    # Leaving 'pick' by another transition resets its counter.
    run = Run(RETRY, registry)
    run.tick("go")
    run.tick("go")
    run.tick("other")
    run.tick("go")  # back to pick
    run.tick("go")
    run.tick("go")
    assert run.leaf == "pick"


# ---------------------------------------------------------------------------------- S17
def test_s17_abort_goes_to_the_safe_state(registry: Registry[type[Behavior]]) -> None:
    body = """
    initial: a
    safe_state: safe
    states:
      a:
        behavior: script
      safe:
        transitions:
          - event: go
            to: a
    """
    run = Run(body, registry)
    result = run.tick("abort")
    assert run.leaf == "safe" and result.transitions[0].trigger == "abort"
    assert LIFECYCLE[-1] == ("?", "stop", "preempted")
    result = run.tick("abort")  # inside the safe state: no effect, but reported, not dropped
    assert run.leaf == "safe" and result.transitions == ()
    assert result.unhandled_events == ("abort",)
    run = Run(body.replace("    safe_state: safe\n", ""), registry)
    assert run.tick("abort").finished is ir.FinalKind.FAILURE


# ---------------------------------------------------------------------------------- S18
def test_s18_every_start_has_one_stop(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        behavior: script
        with: {after: 0.2 s}
        transitions:
          - outcome: done
            to: b
      b:
        behavior: script
        transitions:
          - event: go
            to: a
    """, registry)
    for k in range(1, 30):
        run.tick(*(["go"] if k % 4 == 0 else []))
    run.interp.stop(3.0)
    calls = [call for _, call, _ in LIFECYCLE]
    assert calls.count("start") == calls.count("stop") > 3
    assert all(a != b for a, b in zip(calls, calls[1:], strict=False))  # start, stop, start...
    assert LIFECYCLE[-1][2] == "shutdown"


# ---------------------------------------------------------------------------------- S19, S20
def test_s19_emit_is_delivered_next_tick(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - event: go
            to: b
            do: [{emit: ping}, {log: went}]
      b:
        transitions:
          - event: ping
            to: c
      c: {}
    """, registry)
    result = run.tick("go")
    assert run.leaf == "b" and result.logs == (("a", "went"),)
    run.tick()
    assert run.leaf == "c"


def test_s20_guards_read_observations_published_signals_and_time(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        behavior: script
        transitions:
          - when: script.progress > 0.25 s and t > 0.3 s and state.time_s > 0.3 s
            to: b
      b:
        transitions:
          - when: state.time_s > 0.25 s
            to: c
      c: {}
    """, registry)
    run.until(3)  # at t=0.3 the published progress is still that of t=0.2
    assert run.leaf == "a"
    run.tick()
    assert run.leaf == "b"
    run.until(6)  # b entered at 0.4; state.time_s is measured from there
    assert run.leaf == "b"
    run.tick()
    assert run.leaf == "c" and run.k == 7


# ---------------------------------------------------------------------------------- S21, S22
def test_s21_variables_are_signals_set_and_cleared_by_actions(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    variables: {carrying: false, lift: 20 cm, count: 0}
    initial: a
    states:
      a:
        transitions:
          - when: not var.carrying and var.lift < 0.3 m and var.count == 0
            event: go
            to: b
            do: [{set: {carrying: true, lift: 50 cm}}]
      b:
        transitions:
          - when: var.carrying and var.lift > 40 cm
            to: c
      c:
        enter: [{set: {count: 2}}]
        transitions:
          - event: other
            to: a
            do: [{clear: [carrying, lift]}]
    """, registry)
    assert run.mission.variables["lift"].value == pytest.approx(0.2)
    assert run.mission.variables["lift"].unit == "m"
    run.tick("go")
    assert run.leaf == "c"  # b's guard read the new values in the same tick
    run.tick("other")
    assert run.leaf == "a"
    run.tick("go")
    assert run.leaf == "a"  # count stays 2: clear named only the other two


def test_s21_set_values_may_be_expressions_evaluated_in_order(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    variables: {count: 0, height: 1 m, high: false}
    initial: a
    states:
      a:
        transitions:
          - event: go
            to: a
            do: [{set: {count: "var.count + 1", height: "var.height + 50 cm",
                        high: "pose.z > var.height"}}]
          - when: var.count >= 3
            to: done
      done: {final: success}
    """, registry, **{"pose.z": 1.7})
    run.tick("go")
    assert run.interp._published == {"var.count": 1.0, "var.height": 1.5, "var.high": True}
    run.tick("go")  # height is 2 m when high is evaluated: in the order written
    assert run.interp._published["var.high"] is False
    run.tick("go")
    assert run.leaf == "done"


def test_s22_action_commands_go_out_once_behind_the_behaviors(
        registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - event: go
            to: b
            do: [release, {estimator: {thrust_gain: freeze, contact_force: reset}}]
      b:
        transitions:
          - event: other
            to: done
            do: [release]
      done: {final: success}
    """, registry)
    result = run.tick("go")
    assert dict(result.commands) == {"gripper": "release",
                                     "estimator": {"thrust_gain": "freeze",
                                                   "contact_force": "reset"}}
    assert dict(run.tick().commands) == {}  # once
    result = run.tick("other")
    assert result.finished is not None and dict(result.commands) == {"gripper": "release"}


def test_variable_and_action_mistakes_are_diagnosed(registry: Registry[type[Behavior]]) -> None:
    def codes(body: str) -> list[tuple[str, str]]:
        result = compile_text("missionlang: 1\nname: t\n" + textwrap.dedent(body),
                              name="t.yaml", registry=registry)
        return [(d.code, d.message) for d in result.diagnostics]
    base = """
    variables: {carrying: false, lift: 20 cm}
    initial: a
    states:
      a:
        enter: [ACTION]
    """
    assert codes(base.replace("ACTION", "{set: {carying: true}}")) == [
        ("ML317", "no variable 'carying'")]
    assert codes(base.replace("ACTION", "{set: {carrying: 1}}")) == [
        ("ML317", "variable 'carrying' is true or false, got the number 1")]
    assert codes(base.replace("ACTION", "{set: {lift: 3 s}}"))[0][0] == "ML306"
    assert codes(base.replace("ACTION", "{clear: [lift, nope]}")) == [
        ("ML317", "no variable 'nope'")]
    assert codes(base.replace("ACTION", "{estimator: {thrust_gain: melt}}"))[0][0] == "ML315"
    assert codes(base.replace("ACTION", '{set: {lift: "var.lift + 1 s"}}'))[0][0] == "ML402"
    assert codes(base.replace("ACTION", '{set: {carrying: "pose.z"}}')) == [
        ("ML317", "variable 'carrying' is true or false; 'pose.z' is a number")]
    assert codes(base.replace("ACTION", '{set: {lift: "not var.carrying"}}')) == [
        ("ML317", "variable 'lift' is a length (m); 'not var.carrying' is true or false")]
    assert codes(base.replace("20 cm", "20 parsecs").replace("ACTION", "release"))[0][0] \
        == "ML306"


def test_plugin_actions_run_and_their_faults_are_reported(
        registry: Registry[type[Behavior]]) -> None:
    from missionlang.actions import ActionSpec, actions

    seen: list[tuple[str, object]] = []

    def beep(ctx: object, arg: object) -> None:
        seen.append((getattr(ctx, "state", "?"), arg))
        if arg == "fail":
            raise RuntimeError("no speaker")

    actions().register(ActionSpec("beep", "test action", {"type": "string"}, run=beep))
    try:
        run = Run("""
        initial: a
        states:
          a:
            transitions:
              - event: go
                to: b
                do: [{beep: hello}, {beep: fail}]
          b: {}
        """, registry)
        result = run.tick("go")
    finally:
        actions().unregister("beep")
    assert seen == [("a", "hello"), ("a", "fail")]
    assert run.leaf == "b" and [f.where for f in result.faults] == ["action"]


# ---------------------------------------------------------------------------------- S23
def test_s23_every_entry_and_exit_is_reported_in_order(registry: Registry[type[Behavior]]
                                                       ) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - {event: go, to: b}
      b:
        transitions:
          - {when: "t >= 0", to: c}
      c:
        initial: c1
        states:
          c1:
            transitions:
              - {when: "t >= 0", to: d}
      d: {}
    """, registry)
    assert run.results[0].moves == ((True, "a"),)  # start reports the initial entries
    assert run.tick().moves == ()  # a quiet tick
    result = run.tick("go")
    assert result.moves == ((False, "a"), (True, "b"), (False, "b"), (True, "c"),
                            (True, "c.c1"), (False, "c.c1"), (False, "c"), (True, "d"))
    assert result.active == ("d",)


def test_s6_an_event_interrupt_takes_when_as_a_condition(registry: Registry[type[Behavior]]
                                                         ) -> None:
    run = Run("""
    initial: a
    interrupts:
      - event: go
        when: pose.z > 1 m
        to: b
        except: [b]
    states:
      a:
        initial: a1
        states:
          a1: {}
      b: {}
    """, registry)
    result = run.tick("go")  # the condition is false: the event is not taken
    assert run.leaf == "a.a1" and result.unhandled_events == ("go",)
    result = run.tick("go", **{"pose.z": 2.0})
    assert run.leaf == "b" and result.transitions[0].trigger == "interrupt"
    assert result.transitions[0].event == "go" and result.unhandled_events == ()
    assert run.tick(**{"pose.z": 2.0}).transitions == ()  # without the event nothing fires


def test_s22_the_arm_power_action_sends_its_command(registry: Registry[type[Behavior]]) -> None:
    run = Run("""
    initial: a
    states:
      a:
        transitions:
          - event: go
            to: b
            do:
              - arm_power: false
      b:
        enter:
          - arm_power: true
    """, registry)
    result = run.tick("go")
    assert run.leaf == "b" and result.commands == {"arm_power": True}  # the later one wins
    assert run.tick().commands == {}  # once, in the tick the actions ran


# ---------------------------------------------------------------------------------- S24
def test_s24_a_run_never_leaves_the_vehicle_flying(tmp_path: Path) -> None:
    """The mission ends at once in the air: the runner's last resort lands the vehicle."""
    from missionlang.adapters.sim import SimAdapter
    from missionlang.runner import RunOutcome, run_mission

    result = compile_text("missionlang: 1\nname: at_once\ninitial: done\n"
                          "states:\n  done: {final: success}\n", name="m.yaml",
                          base_dir=tmp_path)
    assert result.mission is not None
    adapter = SimAdapter(world=DOCS.parents[1] / "tests" / "worlds" / "wall_airborne.yaml")
    summary = run_mission(result.mission, adapter)
    assert summary.outcome is RunOutcome.SUCCESS and summary.ended_by == "last_resort"
    assert summary.last_resort is not None and summary.last_resort["result"] == "landed"
    assert adapter.vehicle.armed is False


# ---------------------------------------------------------------------------------- S25
def test_s25_an_unhealthy_sensor_holds_its_last_good_values(tmp_path: Path) -> None:
    """A NaN altitude for 0.1 s: guards see the held value and position.healthy false."""
    from collections.abc import Mapping as _Mapping

    from missionlang.adapters.base import Adapter
    from missionlang.runner import run_mission
    from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue

    class Glitch(Adapter):
        name = "test_glitch"

        def signals(self) -> SignalCatalogue:
            return SignalCatalogue(STANDARD_SIGNALS[n] for n in ("pose.z", "autopilot.armed"))

        def capabilities(self) -> frozenset[str]:
            return frozenset()

        def observe(self, t: float) -> _Mapping[str, Any]:
            return {"pose.z": math.nan if 0.2 <= t < 0.3 else 1.0, "autopilot.armed": False}

        def command(self, t: float, commands: _Mapping[str, Any]) -> None:
            return None

    text = """missionlang: 1
name: s25
initial: a
states:
  a:
    transitions:
      - when: not position.healthy
        to: b
  b:
    transitions:
      - when: pose.z != 1 m
        to: wrong
      - when: position.healthy
        to: ok
  ok: {final: success}
  wrong: {final: failure}
"""
    result = compile_text(text, name="m.yaml", base_dir=tmp_path)
    assert result.mission is not None, [str(d) for d in result.diagnostics]
    summary = run_mission(result.mission, Glitch())
    assert summary.final_state == "ok"
    assert [(tr["to"], tr["t"]) for tr in summary.transitions] == [("b", 0.2), ("ok", 0.3)]


# ---------------------------------------------------------------------------------- S26
def test_s26_a_stalling_behavior_is_a_fault_on_the_wall_clock(
        registry: Registry[type[Behavior]]) -> None:
    """The runner turns a real-time tick of more than 3 periods into the behavior's error."""
    from missionlang import runner

    assert runner.OVERRUN_FAULT_TICKS == 3
    run = Run("""
initial: a
safe_state: stalled
states:
  a:
    behavior: script
    with: {after: 10 s}
    transitions:
      - outcome: done
        to: b
  b: {final: success}
  stalled: {final: failure}
""", registry)
    rec = runner._Recorder(None)
    runner._overran(run.interp, 0.1, 0.1, 0.02, rec)
    assert [f["where"] for f in rec.faults] == ["overrun"]
    run.tick()
    assert run.leaf == "stalled" and run.results[-1].finished is not None


# ---------------------------------------------------------------------------------- S27
HISTORY = """
initial: work
interrupts:
  - event: ping
    to: paused
    resume: true
states:
  work:
    history: {kind}
    initial: one
    states:
      one:
        transitions:
          - event: go
            to: two
      two:
        initial: two_a
        enter:
          - log: entered two
        states:
          two_a:
            transitions:
              - event: go
                to: two_b
          two_b:
            behavior: script
            with: {{after: 0.5 s}}
            transitions:
              - outcome: done
                to: complete
      complete: {{final: success}}
    transitions:
      - outcome: done
        to: done
  paused:
    transitions:
      - event: other
        to: work.history
  done: {{final: success}}
"""


def _entries(run: Run) -> list[str]:
    return [name for r in run.results for entered, name in r.moves if entered]


@pytest.mark.parametrize(("kind", "resumed"), [("shallow", "work.two.two_a"),
                                               ("deep", "work.two.two_b")])
def test_s27_history_re_enters_what_the_composite_remembered(
        registry: Registry[type[Behavior]], kind: str, resumed: str) -> None:
    """Shallow history re-enters the remembered child with its default entry; deep history
    the innermost state, through its ancestors; entry actions run on the way down."""
    run = Run(HISTORY.format(kind=kind), registry)
    run.tick("go")
    run.tick("go")
    assert run.leaf == "work.two.two_b"
    run.tick("ping")
    assert run.leaf == "paused"
    run.tick("other")
    assert run.leaf == resumed
    back = [n for entered, n in run.results[-1].moves if entered]
    assert back[:2] == ["work", "work.two"]
    assert back[-1] == resumed
    assert ("work.two", "entered two") in run.results[-1].logs


def test_s27_history_before_any_exit_is_the_initial_state(
        registry: Registry[type[Behavior]]) -> None:
    text = HISTORY.format(kind="deep").replace("initial: work", "initial: paused")
    run = Run(text, registry)
    run.tick("other")
    assert run.leaf == "work.one"


def test_s27_timers_restart_on_re_entry(registry: Registry[type[Behavior]]) -> None:
    """A behavior re-entered through deep history starts again: its 0.5 s counts anew."""
    run = Run(HISTORY.format(kind="deep"), registry)
    run.tick("go")
    run.tick("go")  # two_b entered at t = 0.2
    run.until(5)  # 0.3 s into it
    run.tick("ping")  # t = 0.6: paused
    run.tick("other")  # t = 0.7: two_b again
    assert run.leaf == "work.two.two_b"
    run.until(11)  # t = 1.1: 0.4 s since the re-entry
    assert run.leaf == "work.two.two_b"
    run.until(13)  # t = 1.3: 0.6 s
    assert run.leaf == "done"


def test_s27_the_history_is_updated_at_each_exit(registry: Registry[type[Behavior]]) -> None:
    run = Run(HISTORY.format(kind="shallow"), registry)
    run.tick("ping")
    run.tick("other")
    assert run.leaf == "work.one"  # left from one: one again
    run.tick("go")
    run.tick("ping")
    run.tick("other")
    assert run.leaf == "work.two.two_a"


def test_s27_a_state_named_history_keeps_its_meaning(
        registry: Registry[type[Behavior]]) -> None:
    """A mission written before history existed may have a child called 'history'."""
    run = Run("""
initial: a
states:
  a:
    initial: b
    states:
      b:
        transitions:
          - event: go
            to: a.history
      history: {final: success}
    transitions:
      - outcome: done
        to: end
  end: {final: success}
""", registry)
    run.tick("go")
    assert run.leaf == "end"


@pytest.mark.parametrize(("body", "code", "message"), [
    ("""
initial: a
states:
  a:
    initial: b
    states:
      b:
        transitions:
          - event: go
            to: a.history
""", "ML318", "'a.history' needs a composite state with 'history:', and 'a' declares none"),
    ("""
initial: a
states:
  a:
    transitions:
      - event: go
        to: a.history
""", "ML318", "'a.history' needs a composite state with 'history:', and 'a' declares none"),
    ("""
initial: a
states:
  a:
    history: deep
    transitions:
      - event: go
        to: a
""", "ML205", "state 'a' has 'history' but no child states"),
    ("""
initial: a
states:
  a:
    history: sometimes
    initial: b
    states:
      b: {final: success}
""", "ML2", "sometimes"),
])
def test_s27_history_diagnostics(registry: Registry[type[Behavior]], body: str, code: str,
                                 message: str) -> None:
    text = "missionlang: 1\nname: t\nevents: {go: g}\n" + textwrap.dedent(body)
    result = compile_text(text, name="t.yaml", registry=registry)
    assert not result.ok
    assert any(d.code.startswith(code) and message in d.message for d in result.diagnostics), \
        [(d.code, d.message) for d in result.diagnostics]
