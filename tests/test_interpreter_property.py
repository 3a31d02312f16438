"""Hypothesis: random valid missions under random events and observations keep the
interpreter's invariants: stop follows start, at most one behavior runs (that of the active leaf),
no command after the end, the active configuration is always a valid chain of states."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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
from missionlang.interpreter import Interpreter
from missionlang.registry import BEHAVIOR_GROUP, Registry, _check_behavior_class

EVENTS = ("go", "stop", "abort")


class Ledger:
    """Every start and stop, by behavior instance."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, str]] = []

    def open_instances(self) -> set[int]:
        state: dict[int, int] = {}
        for ident, call in self.calls:
            state[ident] = state.get(ident, 0) + (1 if call == "start" else -1)
        assert all(v in (0, 1) for v in state.values()), "stop without start, or twice"
        return {i for i, v in state.items() if v == 1}


LEDGER = Ledger()


class Prop(Behavior):
    """Runs for a while, then finishes with one of its outcomes; sometimes misbehaves."""

    name = "prop"
    summary = "property-test behavior"
    params_schema = params_object({
        "after": quantity_param("s", "when to finish", default=0.3),
        "outcome": {"type": "string", "default": "done", "description": "outcome"},
        "fault": {"type": "boolean", "default": False, "description": "raise in step"},
    })
    success_outcomes = ("done",)
    failure_outcomes = ("lost",)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.params, self.t0 = params, t
        LEDGER.calls.append((id(self), "start"))

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        if self.params["fault"] and t - self.t0 > 0.15:
            raise RuntimeError("planned fault")
        if t - self.t0 >= self.params["after"]:
            return StepResult(self.params["outcome"])
        return StepResult(Status.RUNNING, {"u": t - self.t0})

    def stop(self, reason: StopReason) -> None:
        LEDGER.calls.append((id(self), "stop"))


REGISTRY: Registry[type[Behavior]] = Registry(BEHAVIOR_GROUP, "behavior", _check_behavior_class,
                                              discover=False)
REGISTRY.register(Prop)


@st.composite
def missions(draw: Any) -> str:
    n_top = draw(st.integers(2, 5))
    top = [f"s{i}" for i in range(n_top)]
    lines = ["missionlang: 1", "name: prop", "events: {go: g, stop: s}", "initial: s0",
             f"safe_state: {draw(st.sampled_from(top))}"]
    if draw(st.booleans()):
        lines += ["interrupts:", "  - when: pose.z > 3 m", f"    to: {draw(st.sampled_from(top))}",
                  f"    except: [{draw(st.sampled_from(top))}]"]
    lines.append("states:")

    def state_lines(name: str, siblings: list[str], indent: str, depth: int) -> list[str]:
        out = [f"{indent}{name}:"]
        kind = draw(st.sampled_from(["plain", "behavior", "final", "composite"]
                                    if depth == 0 else ["plain", "behavior", "final"]))
        if kind == "final":
            return out + [f"{indent}  final: {draw(st.sampled_from(['success', 'failure']))}"]
        children: list[str] = []
        if kind == "composite":
            children = [f"c{i}" for i in range(draw(st.integers(1, 3)))]
            out.append(f"{indent}  initial: c0")
        if kind == "behavior":
            outcome = draw(st.sampled_from(["done", "lost"]))
            fault = draw(st.booleans())
            out += [f"{indent}  behavior: prop",
                    f"{indent}  with: {{after: {draw(st.sampled_from([0, 0.1, 0.5]))}, "
                    f"outcome: {outcome}, fault: {str(fault).lower()}}}"]
        transitions = []
        for _ in range(draw(st.integers(0, 3))):
            target = draw(st.sampled_from(siblings))
            trigger = draw(st.sampled_from(
                ["event: go", "event: stop", "after: 0.2 s", "when: pose.z > 1 m",
                 "when: pose.z < 0.5 m for 0.2 s"] +
                (["outcome: done", "outcome: lost"] if kind == "behavior" else []) +
                (["outcome: done"] if kind == "composite" else [])))
            transitions.append(f"{indent}    - {trigger}")
            transitions.append(f"{indent}      to: {target}")
            if draw(st.booleans()):
                transitions.append(f"{indent}      retry: {{max: 1, then: {siblings[0]}}}")
        if transitions:
            out += [f"{indent}  transitions:", *transitions]
        if children:
            out.append(f"{indent}  states:")
            has_final = False
            for child in children:
                sub = state_lines(child, children, indent + "    ", depth + 1)
                has_final = has_final or any("final:" in s for s in sub)
                out += sub
            if not has_final:
                out += [f"{indent}    c_end:", f"{indent}      final: success"]
        if len(out) == 1:
            out[0] = f"{indent}{name}: {{}}"  # a state with nothing to do is an empty mapping
        return out

    for name in top:
        lines += state_lines(name, top, "  ", 0)
    return "\n".join(lines) + "\n"


STEPS = st.lists(st.tuples(st.floats(0, 4), st.lists(st.sampled_from(EVENTS), max_size=2)),
                 min_size=1, max_size=60)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=missions(), steps=STEPS)
def test_invariants_hold(text: str, steps: list[tuple[float, list[str]]]) -> None:
    result = compile_text(text, name="prop.yaml", registry=REGISTRY)
    if not result.ok:  # a random mission may break a rule the compiler enforces; skip those
        assert result.diagnostics
        return
    mission = result.mission
    assert mission is not None
    LEDGER.calls.clear()
    interp = Interpreter(mission, registry=REGISTRY)
    signals: dict[str, Any] = {"pose.z": 0.0}
    outcome = interp.start(0.0, signals)
    finished_at = None
    for k, (z, events) in enumerate(steps, start=1):
        signals["pose.z"] = z
        outcome = interp.tick(k * 0.05, signals, events)
        _check_configuration(mission, outcome.active, outcome.finished)
        running = LEDGER.open_instances()
        assert len(running) <= 1, "more than one behavior running"
        live = interp._running  # the one running behavior, if any, belongs to the active leaf
        if live is not None:
            assert live.state == interp.leaf
            assert mission.states[live.state].behavior is not None
        if outcome.finished is not None:
            finished_at = finished_at or k
            assert not running
        if finished_at is not None and k > finished_at:
            assert outcome.commands == {} and outcome.transitions == ()
    interp.stop(len(steps) * 0.05)
    assert LEDGER.open_instances() == set(), "a started behavior was never stopped"


def _check_configuration(mission: ir.Mission, active: tuple[str, ...],
                         finished: ir.FinalKind | None) -> None:
    assert active, "no active state"
    assert mission.states[active[0]].parent is None
    for parent, child in zip(active, active[1:], strict=False):
        assert mission.states[child].parent == parent
    leaf = mission.states[active[-1]]
    assert leaf.kind is not ir.StateKind.COMPOSITE, "a composite state as the innermost state"
    if finished is not None:
        assert leaf.kind is ir.StateKind.FINAL or finished is ir.FinalKind.FAILURE
