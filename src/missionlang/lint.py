"""The mission linter: the recovery story checked before a mission flies (docs/lint-rules.md).

Owns the rules (``RULES``: stable codes L001-L016 with their default severity and a title),
:func:`lint_mission`, which runs them on a compiled :class:`~missionlang.ir.Mission` and returns
findings as :class:`~missionlang.diagnostics.Diagnostic` records (each with a counter-example
path from the initial state where one exists), the ``# missionlang: disable=CODE`` line
suppression, and the SARIF 2.1.0 rendering (:func:`render_sarif`; text, JSON and GitHub go
through missionlang.diagnostics).

The model: the mission is in one *leaf* state at a time (with its ancestors active). From a
leaf, the transitions of the leaf and of every ancestor, and the interrupts that are not
suspended (S4: excepted or targeting an active state), lead to the leaf their target enters
(down the ``initial`` children). A final child of a composite finishes it (S14) and continues
with the composite's ``outcome: done|failed`` transitions. An unhandled failure goes to
``safe_state`` (S12), and so does ``abort``. A retry's ``then`` is an edge too. The rules
about getting stuck (L002, L006) count only the mission's own edges, not the implicit
``abort``.

Imports the IR, diagnostics, guards (to re-read guard text), signals and the behavior
registry; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import json
import re
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from missionlang import ir
from missionlang.behavior import ERROR_OUTCOME
from missionlang.diagnostics import Diagnostic, Severity
from missionlang.guards import Compare, GuardError, Name, Number, parse_guard
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue

__all__ = ["RULES", "Rule", "lint_mission", "render_sarif", "suppressed"]


@dataclass(frozen=True)
class Rule:
    code: str
    title: str
    severity: Severity


RULES: Mapping[str, Rule] = {r.code: r for r in (
    Rule("L001", "unreachable state", Severity.WARNING),
    Rule("L002", "non-final state with no way out", Severity.ERROR),
    Rule("L003", "failure outcome nothing handles", Severity.WARNING),
    Rule("L004", "blocking behavior without a timeout", Severity.WARNING),
    Rule("L005", "recovery cycle without a retry bound", Severity.WARNING),
    Rule("L006", "neither safe_state nor a final state can be reached", Severity.ERROR),
    Rule("L007", "transition shadowed by an earlier one", Severity.WARNING),
    Rule("L008", "unused param", Severity.WARNING),
    Rule("L009", "unused event", Severity.WARNING),
    Rule("L010", "interrupt that can never fire", Severity.WARNING),
    Rule("L011", "'for' duration shorter than one tick", Severity.WARNING),
    Rule("L012", "bare number compared with a quantity", Severity.WARNING),
    Rule("L013", "safety path that can end in success", Severity.WARNING),
    Rule("L014", "declared event dropped silently", Severity.WARNING),
    Rule("L015", "needed resource lost with no way out", Severity.WARNING),
    Rule("L016", "safety path that can end in the air", Severity.WARNING),
)}

#: Where each rule is explained (SARIF's helpUri must be an absolute URI).
DOCS_URL = "https://github.com/missionlang/missionlang/blob/main/docs/lint-rules.md"
_DISABLE = re.compile(r"#\s*missionlang:\s*disable=([A-Za-z0-9_,\s]+)")


@dataclass(frozen=True)
class _Edge:
    target_leaf: str
    label: str  # how it is written: "outcome 'lost'", "after 5 s", "interrupt 0"
    transition: ir.Transition | None  # None for interrupts and implicit edges
    implicit: bool = False  # abort / S12 fallback to safe_state
    give_up: bool = False  # a retry's 'then' edge (it resets the counter, S16)
    interrupt: ir.Interrupt | None = None


class _Model:
    def __init__(self, mission: ir.Mission, can_block: Mapping[str, bool]):
        self.m = mission
        self.states = mission.states
        self.can_block = can_block
        self.leaves = [n for n, s in self.states.items() if s.kind is not ir.StateKind.COMPOSITE]
        self.start = self.enter(mission.initial)
        self.edges = {leaf: list(self._edges(leaf)) for leaf in self.leaves}

    def chain(self, name: str) -> list[str]:
        out = []
        current: str | None = name
        while current is not None:
            out.append(current)
            current = self.states[current].parent
        return out

    def enter(self, name: str) -> str:
        state = self.states[name]
        while state.kind is ir.StateKind.COMPOSITE and state.initial is not None:
            state = self.states[state.initial]
        return state.name

    def entered(self, name: str, history: bool) -> tuple[str, ...]:
        """The leaves a transition to ``name`` can enter: one, or for ``name.history`` each
        the history could have remembered (S27; the lint follows all of them, since which one
        depends on the run)."""
        return self.m.history_leaves(name) if history else (self.enter(name),)

    def handled_outcomes(self, name: str) -> set[str]:
        return {t.outcome for t in self.states[name].transitions
                if t.trigger is ir.TriggerKind.OUTCOME and t.outcome is not None}

    def _edges(self, leaf: str) -> Iterator[_Edge]:
        state = self.states[leaf]
        chain = self.chain(leaf)
        if state.kind is ir.StateKind.FINAL:
            if state.parent is None:
                return  # the mission ends
            parent = self.states[state.parent]
            outcome = ir.COMPOSITE_DONE if state.final is ir.FinalKind.SUCCESS \
                else ir.COMPOSITE_FAILED
            for t in parent.transitions:
                if t.trigger is ir.TriggerKind.OUTCOME and t.outcome == outcome:
                    yield from self._transition_edges(t)
            if outcome not in self.handled_outcomes(parent.name) and self.m.safe_state and \
                    outcome == ir.COMPOSITE_FAILED:
                yield _Edge(self.enter(self.m.safe_state), "unhandled 'failed'", None, True)
            return
        for name in chain:
            for t in self.states[name].transitions:
                yield from self._transition_edges(t)
        abort_handled = False
        for it in self.m.interrupts:
            if it.except_states.intersection(chain) or it.target in chain:
                continue
            abort_handled |= it.event == ir.ABORT_EVENT and it.guard is None
            for leaf_ in self.entered(it.target, it.history):
                yield _Edge(leaf_, f"interrupt {it.index}", None, interrupt=it)
        abort_handled |= any(t.event == ir.ABORT_EVENT and t.guard is None
                             for name in chain for t in self.states[name].transitions)
        safe = self.m.safe_state
        if safe is not None and safe not in chain:
            if state.behavior is not None:
                unhandled = set(state.failure_outcomes) - self.handled_outcomes(leaf)
                if unhandled:
                    yield _Edge(self.enter(safe), "unhandled failure", None, True)
            if not abort_handled:  # S17: only an abort nothing consumes goes to safe_state
                yield _Edge(self.enter(safe), "abort", None, True)

    def _transition_edges(self, t: ir.Transition) -> Iterator[_Edge]:
        for leaf in self.entered(t.target, t.history):
            yield _Edge(leaf, _trigger_text(t), t)
        if t.retry is not None:
            yield _Edge(self.enter(t.retry.then), _trigger_text(t) + " (retries used up)", t,
                        give_up=True)

    def reach(self, start: str, *, explicit_only: bool = False,
              skip: frozenset[str] | None = None) -> dict[str, tuple[str, str] | None]:
        """Leaves reachable from ``start``, each with its predecessor and edge label."""
        parents: dict[str, tuple[str, str] | None] = {start: None}
        queue = deque([start])
        while queue:
            leaf = queue.popleft()
            for e in self.edges[leaf]:
                if explicit_only and e.implicit:
                    continue
                if skip is not None and (e.transition is None
                                         or (e.transition.id in skip and not e.give_up)):
                    continue  # the loop search (L005) follows the mission's own transitions
                if e.target_leaf not in parents:
                    parents[e.target_leaf] = (leaf, e.label)
                    queue.append(e.target_leaf)
        return parents

    def path_text(self, parents: Mapping[str, tuple[str, str] | None], leaf: str) -> str:
        steps = [leaf]
        current = parents.get(leaf)
        while current is not None:
            steps.append(current[0])
            current = parents.get(current[0])
        return " → ".join(reversed(steps))


def _trigger_text(t: ir.Transition) -> str:
    if t.trigger is ir.TriggerKind.EVENT:
        return f"event '{t.event}'"
    if t.trigger is ir.TriggerKind.OUTCOME:
        return f"outcome '{t.outcome}'"
    if t.trigger is ir.TriggerKind.AFTER:
        return f"after {t.after_s:g} s"
    return f"when {t.guard.text if t.guard else ''}"


def lint_mission(mission: ir.Mission, *, can_block: Mapping[str, bool] | None = None,
                 signals: SignalCatalogue | None = None,
                 needs: Mapping[str, Mapping[str, str | None]] | None = None,
                 flight: Mapping[str, tuple[str, frozenset[str]]] | None = None
                 ) -> list[Diagnostic]:
    """Every finding of every rule on ``mission``, in file and line order. ``can_block`` maps
    a state's name to whether its behavior can run forever with its params (default: each
    behavior class's ``blocks(params)``, from the behavior registry); ``signals`` is the
    catalogue guards were checked against (default: the standard signals, the behaviors'
    published ones and the mission's variables); ``flight`` maps a behavior state to
    ``flies`` or ``lands`` and the outcomes that hand the vehicle off (default: from each
    behavior class's ``needs``, ``lands`` and ``hands_off_outcomes``)."""
    if can_block is None:
        can_block = _can_block(mission)
    if signals is None:
        signals = _catalogue(mission)
    model = _Model(mission, can_block)
    findings: list[Diagnostic] = []
    reached = model.reach(model.start)
    findings += _unreachable(model, reached)
    findings += _stuck(model, reached)
    findings += _unhandled_outcomes(model, reached)
    findings += _blocking(model)
    findings += _unbounded_recovery(model, reached)
    findings += _shadowed(model)
    findings += _unused(mission)
    findings += _dead_interrupts(model, reached)
    findings += _short_holds(mission)
    findings += _bare_numbers(mission, signals)
    findings += _safety_to_success(model, reached)
    findings += _dropped_events(model, reached)
    needs = _needs(mission) if needs is None else needs
    findings += _lost_resources(model, reached, needs)
    findings += _ends_in_air(model, reached, _flight(mission, needs) if flight is None
                             else flight)
    findings.sort(key=lambda d: (d.file, d.line, d.column, d.code))
    return findings


def _finding(code: str, origin: ir.Origin, message: str, hint: str | None = None
             ) -> Diagnostic:
    return Diagnostic(origin.file, origin.line, origin.column, code, message, hint=hint,
                      severity=RULES[code].severity)


def _unreachable(model: _Model, reached: Mapping[str, object]) -> list[Diagnostic]:
    active = {s for leaf in reached for s in model.chain(leaf)}
    out = []
    for name, state in model.states.items():
        if name in active:
            continue
        if state.parent is not None and state.parent not in active:
            continue  # its composite is reported
        out.append(_finding("L001", state.origin, f"state '{name}' can never be entered",
                            "no transition, interrupt or initial leads to it; remove it or add "
                            "a transition to it"))
    return out


def _stuck(model: _Model, reached: Mapping[str, tuple[str, str] | None]) -> list[Diagnostic]:
    out = []
    safe = model.m.safe_state
    # The leaves from which a top-level final state or the safe state can be reached: one
    # search backwards from those, over the mission's own edges.
    backwards: dict[str, list[str]] = {leaf: [] for leaf in model.leaves}
    for leaf, edges in model.edges.items():
        for e in edges:
            if not e.implicit:
                backwards[e.target_leaf].append(leaf)
    goals = [leaf for leaf in model.leaves
             if (model.states[leaf].kind is ir.StateKind.FINAL
                 and model.states[leaf].parent is None)
             or (safe is not None and safe in model.chain(leaf))]
    can_finish = set(goals)
    queue = deque(goals)
    while queue:
        for before in backwards[queue.popleft()]:
            if before not in can_finish:
                can_finish.add(before)
                queue.append(before)
    for leaf in reached:
        state = model.states[leaf]
        if state.kind is ir.StateKind.FINAL and state.parent is None:
            continue
        if not any(not e.implicit for e in model.edges[leaf]):
            out.append(_finding(
                "L002", state.origin, f"state '{leaf}' has no way out "
                f"(path: {model.path_text(reached, leaf)})",
                "add a transition (an outcome, an 'after' timeout) or make it final"))
        elif leaf not in can_finish:
            out.append(_finding(
                "L006", state.origin, f"from state '{leaf}' neither safe_state nor a final "
                f"state can be reached (path: {model.path_text(reached, leaf)})",
                "its transitions only lead round in a loop; give the loop an exit"))
    return out


def _unhandled_outcomes(model: _Model, reached: Mapping[str, tuple[str, str] | None]
                        ) -> list[Diagnostic]:
    out = []
    for name, state in model.states.items():
        if state.behavior is None:
            continue
        handled = model.handled_outcomes(name)
        for outcome in state.failure_outcomes:
            if outcome in handled or outcome == ERROR_OUTCOME:
                continue  # 'error' (a plugin fault) always goes to safe_state (S13)
            where = f" (path: {model.path_text(reached, name)})" if name in reached else ""
            fallback = (f"it goes to safe_state '{model.m.safe_state}' (S12)"
                        if model.m.safe_state else "with no safe_state the mission stops there")
            out.append(_finding(
                "L003", state.origin, f"{name}: outcome '{outcome}' of behavior "
                f"'{state.behavior}' is not handled{where}",
                f"add '- outcome: {outcome}' with a recovery target; unhandled, {fallback}"))
    return out


def _blocking(model: _Model) -> list[Diagnostic]:
    out = []
    for name, state in model.states.items():
        if state.behavior is None or not model.can_block.get(name, True):
            continue
        timed = False
        for ancestor in model.chain(name):
            for t in model.states[ancestor].transitions:
                if t.trigger is ir.TriggerKind.AFTER or (
                        t.guard is not None and t.guard.signals & {"state.time_s", "t"}):
                    timed = True
        if not timed:
            out.append(_finding(
                "L004", state.origin, f"state '{name}' runs '{state.behavior}', which can run "
                "forever, and has no timeout", "add '- after: 30 s' (to a recovery state) on "
                "it or on a composite around it"))
    return out


def _unbounded_recovery(model: _Model, reached: Mapping[str, tuple[str, str] | None]
                        ) -> list[Diagnostic]:
    out = []
    bounded = frozenset(t.id for t in model.m.transitions() if t.retry is not None)
    component = _components(model, bounded)
    for t in model.m.transitions():
        if t.recovery and t.retry is not None:
            # Its bound holds only if giving up does not lead back: the 'then' edge resets the
            # counter (S16), so a way back from there to the source repeats it for ever.
            then = model.enter(t.retry.then)
            back = [leaf for leaf in model.leaves if t.source in model.chain(leaf)
                    and component[leaf] == component[then]]
            if back:
                ahead = model.reach(then, explicit_only=True, skip=bounded)
                out.append(_finding(
                    "L005", t.origin, f"recovery edge {t.source} → {t.target} gives up to "
                    f"{t.retry.then}, which leads back ({model.path_text(ahead, back[0])}): "
                    "each time round its retry count starts again",
                    "give up to a state that does not lead back (land, a final state), or "
                    "bound the way back"))
            continue
        if not t.recovery:
            continue
        # It can repeat when its target (any a history can enter) leads back to a leaf inside
        # its source: the two are in one strongly connected component of the graph without
        # retry-bounded edges.
        for target in model.entered(t.target, t.history):
            back = [leaf for leaf in model.leaves if t.source in model.chain(leaf)
                    and component[leaf] == component[target]]
            if back:
                break
        if not back:
            continue
        ahead = model.reach(target, explicit_only=True, skip=bounded)
        cycle = model.path_text(ahead, back[0])
        out.append(_finding(
            "L005", t.origin, f"recovery edge {t.source} → {t.target} ({_trigger_text(t)}) "
            f"can repeat forever: {t.source} → {cycle}",
            "bound it: 'retry: {max: 3, then: STATE}' on this transition or one in the loop"))
    return out


def _components(model: _Model, skip: frozenset[str]) -> dict[str, int]:
    """Strongly connected components (Tarjan's algorithm, iterative) of the leaves over the
    mission's own transitions, leaving out those in ``skip`` (their give-up edges stay) and the
    interrupts: those are the safety policy, fired from outside (a pilot's switch), not a way
    a retry loop closes by itself."""
    graph = {leaf: [e.target_leaf for e in edges if e.transition is not None
                    and not (e.transition.id in skip and not e.give_up)]
             for leaf, edges in model.edges.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    component: dict[str, int] = {}
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            recurse = False
            for j in range(i, len(graph[node])):
                nxt = graph[node][j]
                if nxt not in index:
                    work.append((node, j + 1))
                    work.append((nxt, 0))
                    recurse = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if recurse:
                continue
            if low[node] == index[node]:
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component[member] = index[node]
                    if member == node:
                        break
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
    return component


def _shadowed(model: _Model) -> list[Diagnostic]:
    out = []
    for state in model.states.values():
        seen: list[ir.Transition] = []
        for t in state.transitions:
            for earlier in seen:
                if earlier.guard is not None or earlier.trigger is not t.trigger:
                    continue
                if (t.trigger is ir.TriggerKind.EVENT and t.event == earlier.event) or \
                        (t.trigger is ir.TriggerKind.OUTCOME and t.outcome == earlier.outcome) \
                        or (t.trigger is ir.TriggerKind.AFTER
                            and (earlier.after_s or 0.0) <= (t.after_s or 0.0)):
                    out.append(_finding(
                        "L007", t.origin, f"{state.name}: this transition ({_trigger_text(t)}) "
                        f"never fires: the earlier one at line {earlier.origin.line} "
                        f"({_trigger_text(earlier)}) always takes it first",
                        "remove it, or give the earlier one a 'when' condition"))
                    break
            seen.append(t)
    return out


def _unused(mission: ir.Mission) -> list[Diagnostic]:
    out = []
    for file, name, origin in mission.params_declared:
        if (file, name) not in mission.params_used:
            out.append(_finding("L008", origin, f"param '{name}' is never used",
                                f"remove it, or refer to it as '${name}'"))
    used = {t.event for t in mission.transitions() if t.event} | \
        {i.event for i in mission.interrupts if i.event} | \
        {str(a.args) for a in _all_actions(mission) if a.name == "emit"}
    for name, origin in mission.event_origins.items():
        if name not in used and name != ir.ABORT_EVENT:
            out.append(_finding("L009", origin, f"event '{name}' is never used",
                                "no transition or interrupt handles it and no action emits it"))
    return out


def _all_actions(mission: ir.Mission) -> Iterable[ir.Action]:
    for s in mission.states.values():
        yield from s.enter
        yield from s.exit
        for t in s.transitions:
            yield from t.actions
    for i in mission.interrupts:
        yield from i.actions


def _dead_interrupts(model: _Model, reached: Mapping[str, object]) -> list[Diagnostic]:
    out = []
    for it in model.m.interrupts:
        live = [leaf for leaf in reached if model.states[leaf].kind is not ir.StateKind.FINAL
                and not it.except_states.intersection(model.chain(leaf))
                and it.target not in model.chain(leaf)]
        if not live:
            out.append(_finding("L010", it.origin, f"interrupt {it.index} (to '{it.target}') "
                                "can never fire: every reachable state is in its 'except' list "
                                "or inside its target", "shorten its 'except' list or remove it"))
    return out


_SAFETY_SEARCH_LIMIT = 20000  # (state, known variables) pairs one safety path may visit


def _safety_starts(model: _Model, reached: Mapping[str, tuple[str, str] | None]
                   ) -> Iterator[tuple[str, _Edge]]:
    """(leaf, edge) for every edge that leaves the mission's work for its safety policy: an
    interrupt that does not resume (``resume: true`` marks a pause), the built-in abort, an
    unhandled failure and a retry's give-up."""
    for leaf in reached:
        for e in model.edges[leaf]:
            if e.interrupt is not None and e.interrupt.resume:
                continue
            if e.interrupt is not None or e.implicit or e.give_up:
                yield leaf, e


def _edge_origin(model: _Model, leaf: str, e: _Edge) -> ir.Origin:
    if e.interrupt is not None:
        return e.interrupt.origin
    if e.transition is not None:
        return e.transition.origin
    safe = model.m.safe_state
    return model.states[safe].origin if safe is not None else model.states[leaf].origin


def _feasible(model: _Model, leaf: str, known: Mapping[str, float | bool],
              params: Mapping[str, object]) -> list[_Edge]:
    """The leaf's edges that can fire on a path with these variable values: an edge whose
    guard is false is out, and so is one behind an earlier transition of the same trigger
    (the same outcome or event) that is sure to fire first (S3)."""
    from missionlang.guard_facts import guard_truth

    out = []
    # (kind, outcome/event) an earlier transition takes for sure, and that transition (the
    # edges of one transition to a history are alternatives, not rivals: S27)
    sure: dict[tuple[str, str | None], ir.Transition] = {}
    for e in model.edges[leaf]:
        t = e.transition
        if t is None or e.give_up:
            if e.interrupt is not None and guard_truth(e.interrupt.guard, known, params) is False:
                continue
            out.append(e)
            continue
        key = (t.trigger.value, t.outcome if t.outcome is not None else t.event)
        if sure.get(key, t) is not t and \
                t.trigger in (ir.TriggerKind.OUTCOME, ir.TriggerKind.EVENT):
            continue
        truth = guard_truth(t.guard, known, params)
        if truth is False:
            continue
        if truth is True:
            sure.setdefault(key, t)
        out.append(e)
    return out


def _moved(model: _Model, src: str, dst: str) -> tuple[list[str], list[str]]:
    """States exited (innermost first) and entered (outermost first) going from leaf src to
    leaf dst (by their chains: a self-transition's exit and re-entry is left out)."""
    before, after = model.chain(src), model.chain(dst)
    exited = [s for s in before if s not in after]
    entered = [s for s in reversed(after) if s not in before]
    return exited, entered


_Config = tuple[str, tuple[tuple[str, float | bool], ...]]  # (leaf, known variables)


def _step(model: _Model, node: _Config, params: Mapping[str, object]
          ) -> Iterator[tuple[_Edge, _Config]]:
    """The feasible edges out of a (leaf, known variables) configuration, each with the
    configuration it leads to (the exit, transition and entry actions applied)."""
    from missionlang.guard_facts import apply_actions

    m = model.m
    here, facts = node
    for e in _feasible(model, here, dict(facts), params):
        now = dict(facts)
        exited, entered = _moved(model, here, e.target_leaf)
        for name in exited:
            apply_actions(model.states[name].exit, now, m.variables)
        do = e.interrupt.actions if e.interrupt is not None else (
            e.transition.actions if e.transition is not None else ())
        apply_actions(do, now, m.variables)
        for name in entered:
            apply_actions(model.states[name].enter, now, m.variables)
        yield e, (e.target_leaf, tuple(sorted(now.items())))


class _Steps:
    """_step with its answers kept: L013's searches (one from the start, one from each safety
    edge) visit the same configurations again and again."""

    def __init__(self, model: _Model, params: Mapping[str, object]):
        self.model = model
        self.params = params
        self._known: dict[_Config, list[tuple[_Edge, _Config]]] = {}

    def __call__(self, node: _Config) -> list[tuple[_Edge, _Config]]:
        out = self._known.get(node)
        if out is None:
            out = self._known[node] = list(_step(self.model, node, self.params))
        return out


def _configurations(model: _Model, steps: _Steps
                    ) -> dict[str, set[tuple[tuple[str, float | bool], ...]]] | None:
    """Every (leaf, known variables) the mission can be in, from its start with the variables'
    initial values; None when there are too many to list (then nothing is assumed)."""
    from missionlang.guard_facts import apply_actions

    m = model.m
    known: dict[str, float | bool] = {name: v.value for name, v in m.variables.items()}
    for name in reversed(model.chain(model.start)):
        apply_actions(model.states[name].enter, known, m.variables)
    first: _Config = (model.start, tuple(sorted(known.items())))
    seen = {first}
    queue = deque([first])
    while queue:
        node = queue.popleft()
        for _, nxt in steps(node):
            if nxt not in seen:
                if len(seen) >= _SAFETY_SEARCH_LIMIT:
                    return None
                seen.add(nxt)
                queue.append(nxt)
    out: dict[str, set[tuple[tuple[str, float | bool], ...]]] = {}
    for leaf, facts in seen:
        out.setdefault(leaf, set()).add(facts)
    return out


def _search_from(steps: _Steps,
                 configs: Mapping[str, set[tuple[tuple[str, float | bool], ...]]] | None,
                 leaf: str, start: _Edge, keep: Callable[[str, _Edge, _Config], bool]
                 ) -> tuple[dict[_Config, tuple[_Config, str] | None], deque[_Config]]:
    """The first step of a search from the safety edge ``start`` out of ``leaf``, in every
    configuration the mission can be in there (one with nothing known when there were too
    many to list): the configurations it leads to that ``keep`` accepts, as the search's
    ``parents`` (each a root) and its queue."""
    facts_here = configs.get(leaf, set()) if configs is not None else {()}
    parents: dict[_Config, tuple[_Config, str] | None] = {}
    queue: deque[_Config] = deque()
    for facts in facts_here:
        for e, nxt in steps((leaf, facts)):
            if e is start or (e.label == start.label and e.target_leaf == start.target_leaf
                              and e.interrupt is start.interrupt):
                if nxt not in parents and keep(leaf, e, nxt):
                    parents[nxt] = None
                    queue.append(nxt)
    return parents, queue


def _path_to(leaf: str, found: _Config,
             parents: Mapping[_Config, tuple[_Config, str] | None]) -> str:
    """The leaves from ``leaf`` to ``found`` along a search's ``parents``, as text."""
    leaves = [found[0]]
    link = parents[found]
    while link is not None:
        leaves.append(link[0][0])
        link = parents[link[0]]
    return " → ".join([leaf, *reversed(leaves)])


def _safety_edge_text(start: _Edge, otherwise: str) -> str:
    """How a finding names the safety edge it starts from (``otherwise`` for a transition)."""
    what = {"abort": "the built-in 'abort'", "unhandled failure": "an unhandled failure",
            "unhandled 'failed'": "an unhandled 'failed'"}.get(start.label)
    if what is not None:
        return what
    if start.interrupt is not None:
        return f"interrupt {start.interrupt.index} (to '{start.interrupt.target}')"
    return otherwise


def _safety_to_success(model: _Model, reached: Mapping[str, tuple[str, str] | None]
                       ) -> list[Diagnostic]:
    """L013: from each safety edge, in every configuration the mission can take it from,
    follow the mission with the variables the path sets; a top-level ``final: success`` state
    that can be reached is a run that was aborted or cut short and still says success."""
    m = model.m
    steps = _Steps(model, {k: p.value for k, p in m.params.items()})
    configs = _configurations(model, steps)
    out: list[Diagnostic] = []
    reported: set[tuple[str, int, int, str]] = set()
    for leaf, start in _safety_starts(model, reached):
        origin = _edge_origin(model, leaf, start)
        key = (origin.file, origin.line, origin.column, start.label.split(" (")[0])
        if key in reported:
            continue
        parents, queue = _search_from(steps, configs, leaf, start,
                                      lambda here, e, nxt: True)
        found: _Config | None = None
        while queue and len(parents) < _SAFETY_SEARCH_LIMIT:
            node = queue.popleft()
            state = model.states[node[0]]
            if state.kind is ir.StateKind.FINAL and state.parent is None:
                if state.final is ir.FinalKind.SUCCESS:
                    found = node
                    break
                continue
            for e, nxt in steps(node):
                if nxt not in parents:
                    parents[nxt] = (node, e.label)
                    queue.append(nxt)
        if found is None:
            continue
        reported.add(key)
        path = _path_to(leaf, found, parents)
        what = _safety_edge_text(start, f"the give-up of {start.label}")
        out.append(_finding(
            "L013", origin, f"{what} can end in the success state '{found[0]}' (path: {path})",
            "end a safety path in a 'final: failure' state, or record it in a variable "
            "('do: [set: {aborted: true}]') that the success transition checks "
            "('when: not var.aborted'); an interrupt that pauses and hands back says "
            "'resume: true'"))
    return out


def _flight(mission: ir.Mission, needs: Mapping[str, Mapping[str, str | None]]
            ) -> dict[str, tuple[str, frozenset[str]]]:
    """Each behavior state: ``lands`` when its behavior lands the vehicle, ``flies`` when it
    flies it (it needs the autopilot's SDK mode), with the outcomes after which the vehicle
    is on the ground or with the pilot; other states are absent."""
    from missionlang.registry import behaviors

    registry = behaviors()
    out: dict[str, tuple[str, frozenset[str]]] = {}
    for state in mission.states.values():
        if state.behavior is None:
            continue
        try:
            cls = registry.get(state.behavior)
            lands = bool(getattr(cls, "lands", False))
            off = frozenset(getattr(cls, "hands_off_outcomes", ()) or ())
        except Exception:  # a broken plugin: the compiler has reported it
            continue
        if lands:
            out[state.name] = ("lands", off)
        elif "sdk_mode" in needs.get(state.name, {}):
            out[state.name] = ("flies", off)
    return out


def _hands_over(guard: ir.Guard | None) -> bool:
    """Whether an edge's guard can only hold with the vehicle out of the executive's hands:
    one of its 'and' terms is ``not autopilot.sdk_mode`` (the pilot has it) or ``not
    autopilot.armed`` (the motors are off)."""
    from missionlang.guards import Boolean, Logic, Not

    if guard is None:
        return False
    try:
        expr = parse_guard(guard.text).expr
    except GuardError:
        return False
    terms = [expr]
    while terms:
        e = terms.pop()
        if isinstance(e, Logic) and e.op == "and":
            terms += [e.left, e.right]
        elif isinstance(e, Not) and isinstance(e.operand, Name) \
                and e.operand.name in _HANDED_OVER:
            return True
        elif isinstance(e, Compare) and e.op in ("==", "!=") and isinstance(e.left, Name) \
                and e.left.name in _HANDED_OVER and isinstance(e.right, Boolean) \
                and e.right.value is (e.op == "!="):
            return True
    return False


_HANDED_OVER = frozenset({"autopilot.sdk_mode", "autopilot.armed"})


def _ends_in_air(model: _Model, reached: Mapping[str, tuple[str, str] | None],
                 flight: Mapping[str, tuple[str, frozenset[str]]]) -> list[Diagnostic]:
    """L016: from each safety edge out of a state that flies the vehicle, follow the mission
    (with the variables the path sets); a top-level final state reached before the path
    enters a state that lands the vehicle, or takes an edge that holds only once the pilot
    has the vehicle or its motors are off (a guard on the switch, or a behavior's outcome
    that says so: takeoff's ``not_armed``, ``manual``), ends the run in the air: only the
    last resort (S24) would then bring it down. A landing that is tried and fails is the last
    resort's by design, so a path through a landing state is not followed further."""
    m = model.m
    steps = _Steps(model, {k: p.value for k, p in m.params.items()})
    configs = _configurations(model, steps)
    out: list[Diagnostic] = []
    reported: set[tuple[str, int, int, str]] = set()

    def kind(leaf: str) -> str | None:
        entry = flight.get(leaf)
        return None if entry is None else entry[0]

    def stops(here: str, e: _Edge, leaf: str) -> bool:
        guard = e.interrupt.guard if e.interrupt is not None else (
            e.transition.guard if e.transition is not None else None)
        t = e.transition
        handed = (t is not None and t.trigger is ir.TriggerKind.OUTCOME and here in flight
                  and t.outcome in flight[here][1])
        return kind(leaf) == "lands" or handed or _hands_over(guard)

    def fires(here: str, e: _Edge) -> bool:
        """An outcome edge fires from a behavior state only on an outcome its behavior has
        (an enclosing state's ``outcome: done`` is its final child's, S14)."""
        state, t = model.states[here], e.transition
        if t is None or t.trigger is not ir.TriggerKind.OUTCOME \
                or state.kind is ir.StateKind.FINAL:
            return True
        return t.outcome in state.outcomes or t.outcome == ERROR_OUTCOME

    def starts() -> Iterator[tuple[str, _Edge]]:
        """The safety edges (L013's), and the transitions on a failure outcome: a
        recovery edge is a safety path too."""
        yield from _safety_starts(model, reached)
        for leaf in reached:
            failures = model.states[leaf].failure_outcomes
            for e in model.edges[leaf]:
                t = e.transition
                if t is not None and t.trigger is ir.TriggerKind.OUTCOME and not e.give_up \
                        and t.outcome in failures and fires(leaf, e):
                    yield leaf, e

    for leaf, start in starts():
        if kind(leaf) != "flies" or stops(leaf, start, start.target_leaf):
            continue
        origin = _edge_origin(model, leaf, start)
        key = (origin.file, origin.line, origin.column, start.label.split(" (")[0])
        if key in reported:
            continue
        parents, queue = _search_from(steps, configs, leaf, start,
                                      lambda here, e, nxt: not stops(here, e, nxt[0]))
        found: _Config | None = None
        while queue and len(parents) < _SAFETY_SEARCH_LIMIT:
            node = queue.popleft()
            state = model.states[node[0]]
            if state.kind is ir.StateKind.FINAL and state.parent is None:
                found = node
                break
            for e, nxt in steps(node):
                if nxt not in parents and fires(node[0], e) and not stops(node[0], e, nxt[0]):
                    parents[nxt] = (node, e.label)
                    queue.append(nxt)
        if found is None:
            continue
        reported.add(key)
        path = _path_to(leaf, found, parents)
        what = _safety_edge_text(start, f"the give-up of {start.label}" if start.give_up
                                 else f"the recovery edge on {start.label}")
        out.append(_finding(
            "L016", origin, f"{what} from '{leaf}', where the vehicle flies, can end the run "
            f"in '{found[0]}' without landing (path: {path})",
            "route the safety path through a landing (a state running 'land', or the "
            "mission's 'touchdown' from missions/lib) before its final state; the last "
            "resort (S24) lands what a run leaves in the air, but a mission should not rely "
            "on it"))
    return out


def _dropped_events(model: _Model, reached: Mapping[str, tuple[str, str] | None]
                    ) -> list[Diagnostic]:
    """L014: a declared event that some reachable non-final states drop: no transition of the
    state or its ancestors and no interrupt there takes it (an event interrupt is suspended in
    its 'except' states and inside its target), and the event's 'ignore' list does not name
    them."""
    m = model.m
    out = []
    handled = {t.event for t in m.transitions() if t.event} | \
        {i.event for i in m.interrupts if i.event}
    for event, origin in m.event_origins.items():
        if event == ir.ABORT_EVENT or event not in handled:
            continue  # an event nothing takes anywhere is L009's
        ignored = m.event_ignores.get(event, frozenset())
        dropping = []
        for leaf in reached:
            state = model.states[leaf]
            if state.kind is ir.StateKind.FINAL or leaf in ignored:
                continue
            chain = model.chain(leaf)
            if any(t.event == event for name in chain for t in model.states[name].transitions):
                continue
            if any(it.event == event and not it.except_states.intersection(chain)
                   and it.target not in chain for it in m.interrupts):
                continue
            dropping.append(leaf)
        if not dropping:
            continue
        shown = ", ".join(f"'{s}'" for s in dropping[:6])
        more = f" and {len(dropping) - 6} more" if len(dropping) > 6 else ""
        out.append(_finding(
            "L014", origin, f"event '{event}' is dropped silently in {len(dropping)} state"
            f"{'s' * (len(dropping) != 1)}: {shown}{more} (path: "
            f"{model.path_text(reached, dropping[0])})",
            f"handle it from anywhere with an interrupt ('- event: {event}' under "
            f"'interrupts:'), or list the states that drop it on purpose: "
            f"'{event}: {{description: ..., ignore: [...]}}'"))
    return out


def _guards(mission: ir.Mission) -> Iterable[ir.Guard]:
    for t in mission.transitions():
        if t.guard is not None:
            yield t.guard
    for i in mission.interrupts:
        if i.guard is not None:
            yield i.guard


def _short_holds(mission: ir.Mission) -> list[Diagnostic]:
    tick = 1.0 / mission.rate_hz
    return [_finding("L011", g.origin, f"'{g.text}': the 'for' duration {g.hold_s:g} s is "
                     f"shorter than one tick ({tick:g} s at {mission.rate_hz:g} Hz), so it "
                     "holds after a single tick", f"write at least {tick:g} s, or drop 'for'")
            for g in _guards(mission) if g.hold_s is not None and 0.0 < g.hold_s < tick - 1e-12]


def _bare_numbers(mission: ir.Mission, signals: SignalCatalogue) -> list[Diagnostic]:
    out = []
    for g in _guards(mission):
        try:
            parsed = parse_guard(g.text)
        except GuardError:  # the compiler parsed it; a guard it could not is not here
            continue
        for node in _walk(parsed.expr):
            if not isinstance(node, Compare):
                continue
            for a, b in ((node.left, node.right), (node.right, node.left)):
                if isinstance(a, Name) and isinstance(b, Number) and not b.has_unit:
                    spec = signals.get(a.name)
                    if spec is not None and spec.type.is_numeric and \
                            not spec.dim.is_dimensionless():
                        out.append(_finding(
                            "L012", g.origin, f"'{g.text}': the bare number {b.text} is taken "
                            f"in {spec.unit}, the unit of '{a.name}'",
                            f"write the unit: '{b.text} {spec.unit}'"))
    return out


def _walk(node: object) -> Iterator[object]:
    yield node
    for attr in ("left", "right", "operand"):
        child = getattr(node, attr, None)
        if child is not None:
            yield from _walk(child)
    for child in getattr(node, "args", ()) or ():
        yield from _walk(child)


def _can_block(mission: ir.Mission) -> dict[str, bool]:
    from missionlang.registry import behaviors

    registry = behaviors()
    out = {}
    for state in mission.states.values():
        if state.behavior is None:
            continue
        try:
            out[state.name] = bool(registry.get(state.behavior).blocks(state.params))
        except Exception:  # a broken plugin: the compiler has reported it
            continue
    return out


def _needs(mission: ir.Mission) -> dict[str, Mapping[str, str | None]]:
    """Each behavior state's Behavior.needs (resource -> the outcome that reports its loss)."""
    from missionlang.registry import behaviors

    registry = behaviors()
    out: dict[str, Mapping[str, str | None]] = {}
    for state in mission.states.values():
        if state.behavior is None:
            continue
        try:
            out[state.name] = dict(getattr(registry.get(state.behavior), "needs", {}) or {})
        except Exception:  # a broken plugin: the compiler has reported it
            continue
    return out


def _lost_resources(model: _Model, reached: Mapping[str, tuple[str, str] | None],
                    needs: Mapping[str, Mapping[str, str | None]]) -> list[Diagnostic]:
    """L015: a state whose behavior needs a resource (arm power, the marker in view, the
    gripper, depth, the autopilot's SDK mode) must have a way out when it is lost: a guard on
    the resource's signal among its transitions (or an enclosing state's), an interrupt there
    whose guard reads the signal, or a handled failure outcome by which the behavior reports
    the loss."""
    from missionlang.behavior import RESOURCES

    out = []
    for leaf in reached:
        state = model.states[leaf]
        wanted = needs.get(leaf, {})
        if not wanted:
            continue
        chain = model.chain(leaf)
        guards = [t.guard for name in chain for t in model.states[name].transitions
                  if t.guard is not None]
        guards += [it.guard for it in model.m.interrupts if it.guard is not None
                   and not it.except_states.intersection(chain) and it.target not in chain]
        handled = model.handled_outcomes(leaf)
        missing = []
        for resource, outcome in wanted.items():
            signal = RESOURCES.get(resource)
            if signal is None:
                continue
            if outcome is not None and outcome in handled:
                continue
            if any(signal in g.signals for g in guards):
                continue
            missing.append((resource, signal, outcome))
        for resource, signal, outcome in missing:
            how = f"handle its outcome '{outcome}', or " if outcome else ""
            out.append(_finding(
                "L015", state.origin, f"state '{leaf}' runs '{state.behavior}', which needs "
                f"{resource.replace('_', ' ')} ({signal}), and nothing takes it away when that "
                f"is lost (path: {model.path_text(reached, leaf)})",
                f"{how}add a transition or an interrupt on '{signal}' that applies there"))
    return out


def _catalogue(mission: ir.Mission) -> SignalCatalogue:
    from missionlang.registry import behaviors
    from missionlang.signals import SignalSpec, SignalType

    catalogue = STANDARD_SIGNALS
    registry = behaviors()
    for name in sorted({s.behavior for s in mission.states.values() if s.behavior}):
        try:
            publishes = registry.get(name).publishes
        except Exception:  # a broken plugin: the compiler has reported it
            continue
        if publishes:
            try:
                catalogue = catalogue.merge(SignalCatalogue(publishes))
            except ValueError:
                continue
    if mission.variables:
        catalogue = catalogue.merge(SignalCatalogue(
            SignalSpec(f"var.{v.name}", SignalType.BOOL if isinstance(v.value, bool)
                       else SignalType.FLOAT, v.unit) for v in mission.variables.values()))
    return catalogue


# ---------------------------------------------------------------------------- suppression
def suppressed(findings: Sequence[Diagnostic]) -> list[Diagnostic]:
    """``findings`` without those whose source line carries
    ``# missionlang: disable=CODE[,CODE...]`` for their code."""
    lines: dict[str, list[str]] = {}
    out = []
    for d in findings:
        if d.file not in lines:
            try:
                lines[d.file] = Path(d.file).read_text(encoding="utf-8").splitlines()
            except OSError:
                lines[d.file] = []
        text = lines[d.file][d.line - 1] if 0 < d.line <= len(lines[d.file]) else ""
        m = _DISABLE.search(text)
        if m and d.code in {c.strip() for c in m.group(1).split(",")}:
            continue
        out.append(d)
    return out


# ---------------------------------------------------------------------------- SARIF
def _artifact_uri(file: str) -> str:
    """A file as SARIF's artifactLocation.uri: an absolute path as a file: URI, a relative one
    as a relative reference; either percent-encoded (a space is not allowed in a URI)."""
    from urllib.parse import quote

    path = Path(file)
    return path.as_uri() if path.is_absolute() else quote(path.as_posix())


def render_sarif(findings: Sequence[Diagnostic], version: str) -> str:
    """A SARIF 2.1.0 log of ``findings`` (one run of missionlang lint)."""
    level = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.NOTE: "note"}
    rules = [{"id": r.code, "name": r.title.replace(" ", "_").replace("'", ""),
              "shortDescription": {"text": r.title},
              "helpUri": f"{DOCS_URL}#{r.code.lower()}",
              "defaultConfiguration": {"level": level[r.severity]}} for r in RULES.values()]
    index = {code: i for i, code in enumerate(RULES)}
    results = []
    for d in findings:
        message = d.message + (f" (hint: {d.hint})" if d.hint else "")
        result: dict[str, object] = {
            "ruleId": d.code, "level": level[d.severity], "message": {"text": message},
            "locations": [{"physicalLocation": {
                "artifactLocation": {"uri": _artifact_uri(d.file)},
                "region": {"startLine": max(1, d.line), "startColumn": max(1, d.column)}}}]}
        if d.code in index:
            result["ruleIndex"] = index[d.code]
        results.append(result)
    log = {
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{"tool": {"driver": {"name": "missionlang", "version": version,
                                      "rules": rules}},
                  "results": results}],
    }
    return json.dumps(log, indent=2)
