"""The interpreter: a deterministic step function over explicit time (docs/semantics.md).

Owns the active configuration of a compiled mission, the time each active state was entered,
retry counters, ``for`` timers, pending events and behavior instances, and advances them one tick
at a time: ``tick(t, signals, events)`` checks interrupts, then the active states' transitions
(innermost first, document order), fires the first enabled one and chains eventless ones up to a
bound, steps the active behavior, handles its outcome at once, and returns a TickResult that says
what happened. It never reads a clock, sleeps or does I/O; a plugin's fault (an exception, a bad
return value, a non-finite command) becomes the ``error`` outcome, never a crash.

Imports the IR, the behavior contract and the registry; must not import the runner, adapters,
CLI or anything heavy.
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NamedTuple

from missionlang import ir
from missionlang.behavior import Behavior, Status, StepResult, StopReason
from missionlang.guards import CheckedValue
from missionlang.registry import Registry, behaviors

MAX_CHAIN = 32  # transitions in one tick before the mission is declared to be looping


class Fault(NamedTuple):
    """A plugin or guard that misbehaved; the mission carried on (usually via ``error``)."""

    t: float
    state: str
    where: str  # "start", "step", "stop", "commands", "result", "guard", "signals", "chain"...
    message: str
    detail: str = ""  # the traceback, when there is one


class TransitionRecord(NamedTuple):
    """One transition that fired (a tuple: one is made per transition, so it must be cheap)."""

    t: float
    source: str  # the innermost active state before
    target: str  # the innermost active state after
    trigger: str  # event, outcome, when, after, interrupt, abort, unhandled_failure, fault
    transition: str  # "<state>#<index>", "interrupt#<index>", or the built-in rule's name
    event: str | None = None
    outcome: str | None = None
    recovery: bool = False
    retry_exhausted: bool = False


class TickResult(NamedTuple):
    """What one tick did (the caller knows when: it passed ``t``). A tuple, not a dataclass:
    one is made per tick, so it must be cheap; a quiet tick returns a shared one."""

    active: tuple[str, ...]  # the active configuration, outermost first
    commands: Mapping[str, Any]
    transitions: tuple[TransitionRecord, ...] = ()
    outcomes: tuple[tuple[str, str], ...] = ()  # (state, outcome) produced this tick
    unhandled_events: tuple[str, ...] = ()
    faults: tuple[Fault, ...] = ()
    logs: tuple[tuple[str, str], ...] = ()  # (state that ran the log action, text)
    finished: ir.FinalKind | None = None
    # every state entered and exited this tick, in the order it happened: (True, state) for an
    # entry, (False, state) for an exit; start() reports the initial entries here too
    moves: tuple[tuple[bool, str], ...] = ()

    @property
    def leaf(self) -> str:
        return self.active[-1] if self.active else ""


_EMPTY: Mapping[str, Any] = ir.EMPTY

# Entry kinds, as small ints: the scan in tick() is the hot loop.
_EVENT, _OUTCOME, _WHEN, _AFTER = 0, 1, 2, 3
_KIND = {ir.TriggerKind.EVENT: _EVENT, ir.TriggerKind.OUTCOME: _OUTCOME,
         ir.TriggerKind.WHEN: _WHEN, ir.TriggerKind.AFTER: _AFTER}


@dataclass(frozen=True, eq=False)
class _Entry:
    """One candidate transition as the scan sees it (interrupts and state transitions alike)."""

    kind: int
    owner: str | None  # the state holding the transition; None for interrupts
    target: str
    guard: Callable[[Any], bool] | None
    hold_s: float | None
    event: str | None
    outcome: str | None
    after_s: float
    actions: tuple[ir.Action, ...]
    recovery: bool
    retry: ir.Retry | None
    name: str  # "<state>#<i>" or "interrupt#<i>"
    history: bool = False  # to the target's history (S27)


class _Context:
    """What a behavior sees: the signal table, the time, its state (read-only by convention)."""

    __slots__ = ("signals", "t", "state")

    def __init__(self, signals: Mapping[str, Any], state: str):
        self.signals = signals
        self.t = 0.0
        self.state = state


class _Env:
    """What a guard sees; one object, updated in place, so a tick allocates nothing for it.
    ``t`` and ``entered`` (when the innermost active state was entered) back the signals ``t``
    and ``state.time_s``, so the adapter's table is read as it is, never copied."""

    __slots__ = ("signals", "active_states", "t", "entered")

    def __init__(self, signals: Mapping[str, Any]):
        self.signals = signals
        self.active_states: frozenset[str] = frozenset()
        self.t = 0.0
        self.entered = 0.0


class _Running:
    """A started behavior of the active leaf state."""

    __slots__ = ("state", "instance", "cls", "context", "done")

    def __init__(self, state: str, instance: Behavior, cls: type[Behavior], context: _Context):
        self.state = state
        self.instance = instance
        self.cls = cls
        self.context = context
        self.done = False


class Interpreter:
    """Runs one compiled mission. Create it, call ``start``, then ``tick`` once per period."""

    def __init__(self, mission: ir.Mission, *,
                 registry: Registry[type[Behavior]] | None = None,
                 max_chain: int = MAX_CHAIN):
        self.mission = mission
        self.registry = registry or behaviors()
        self.max_chain = max_chain
        self._states = mission.states
        self._table: dict[str, Any] = {}
        self._env = _Env(self._table)
        # Behaviors' published signals and the mission variables (var.NAME), merged into
        # the signal table every tick.
        self._published: dict[str, Any] = {f"var.{v.name}": v.value
                                           for v in mission.variables.values()}
        # The adapter commands of this tick's actions (release, estimator, plugins').
        self._action_commands: dict[str, Any] = {}
        self._command_actions = _command_actions(mission)
        self._leaf = ""
        self._active: tuple[str, ...] = ()
        self._entered: dict[str, float] = {}
        self._retries: dict[str, int] = {}
        self._timers: dict[str, tuple[float, int]] = {}
        self._pending: list[str] = []  # FIFO: emitted events first, then external (S5)
        self._offer = True  # may the scan offer the first pending event (S5)?
        self._emitted: list[str] = []
        self._running: _Running | None = None
        self._finished: ir.FinalKind | None = None
        self._started = False
        self._tick_no = 0
        self._t = 0.0
        self._outcome: tuple[str, str] | None = None
        # per-tick records (lists reused; turned into tuples only when something happened)
        self._transitions: list[TransitionRecord] = []
        self._outcomes: list[tuple[str, str]] = []
        self._faults: list[Fault] = []
        self._logs: list[tuple[str, str]] = []
        self._moves: list[tuple[bool, str]] = []
        self._ignored: list[str] = []  # events consumed without effect: reported as unhandled
        self._dirty = False
        self._quiet = False  # set after each tick: may the next one take the fast path?
        self._fault_keys: set[tuple[str, str]] = set()
        self._classes: dict[str, type[Behavior]] = {}
        self._interrupts = tuple(self._interrupt_entry(i) for i in mission.interrupts)
        self._own = {name: tuple(self._transition_entry(t) for t in s.transitions)
                     for name, s in mission.states.items()}
        self._checks: dict[str, tuple[_Entry, ...]] = {}
        self._retry_ids = {n: tuple(t.id for t in st.transitions if t.retry is not None)
                           for n, st in mission.states.items()}
        self._hold_ids = {n: tuple(t.id for t in st.transitions
                                   if t.guard is not None and t.guard.hold_s is not None)
                          for n, st in mission.states.items()}
        # states whose checks are all plain guards, and those guards (the fast path's)
        self._plain: dict[str, tuple[Callable[[Any], bool], ...]] = {}
        self._fast_guards: tuple[Callable[[Any], bool], ...] | None = None
        self._quiet_results: dict[str, TickResult] = {}
        self._quiet_result = TickResult((), _EMPTY)
        self._configs: dict[str, tuple[tuple[str, ...], frozenset[str]]] = {}
        self._safe = mission.safe_state
        self._safe_region = frozenset(
            n for n in mission.states
            if self._safe is not None and (n == self._safe or n.startswith(self._safe + ".")))
        # S27: the composites with 'history:', and what each remembered when it was last left
        self._history_kinds = {n: s.history for n, s in mission.states.items()
                               if s.history is not None}
        self._remembered: dict[str, str] = {}
        self._prepare_faults: list[Fault] = []
        self._forced: tuple[str, str] | None = None  # force_outcome's, until taken
        self._prepare()

    def _prepare(self) -> None:
        """Load every behavior class the mission runs and let each prepare for its states'
        params (Behavior.prepare), so that no tick imports or compiles. A class that does not
        load is reported when its state starts, as before; a prepare that raises is a fault
        reported by start()."""
        for state in self._states.values():
            if state.behavior is None:
                continue
            try:
                cls = self._behavior_class(state.behavior)
            except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
                raise
            except BaseException:  # noqa: S112 - _start_behavior reports it, with its traceback
                continue
            try:
                cls.prepare(state.params)
            except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
                raise
            except BaseException as exc:
                self._prepare_faults.append(Fault(
                    0.0, state.name, "prepare", f"behavior '{state.behavior}' raised in "
                    f"prepare(): {type(exc).__name__}: {exc}", traceback.format_exc()))

    # ------------------------------------------------------------------ public
    @property
    def active(self) -> tuple[str, ...]:
        return self._active

    @property
    def leaf(self) -> str:
        return self._leaf

    @property
    def finished(self) -> ir.FinalKind | None:
        return self._finished

    @property
    def behavior_state(self) -> str | None:
        """The state whose behavior is running, if one is."""
        return self._running.state if self._running is not None else None

    @property
    def signal_table(self) -> Mapping[str, Any]:
        """The table guards and behaviors read this tick: the observations, the behaviors'
        published signals and the variables (read-only)."""
        return MappingProxyType(self._env.signals)

    def time_in_state(self, state: str, t: float) -> float:
        return t - self._entered[state]

    def start(self, t: float, signals: Mapping[str, Any] | None = None,
              events: Sequence[str] = (), *, initial: str | None = None,
              variables: Mapping[str, float | bool] | None = None) -> TickResult:
        """Enter the initial state (and its initial children) at time ``t``; ``events`` due at
        ``t`` are pending for the transitions that can fire at once.

        A test may start elsewhere: ``initial`` is any state of the mission (its ancestors are
        entered first, outermost first, with their entry actions, then its initial children),
        and ``variables`` gives mission variables other start values (checked by the caller:
        names declared, values of the variable's type)."""
        if self._started:
            raise RuntimeError("the interpreter has already started")
        target = self.mission.initial if initial is None else initial
        if target not in self._states:
            raise ValueError(f"the mission has no state '{target}'")
        for name, value in (variables or {}).items():
            if name not in self.mission.variables:
                raise ValueError(f"the mission has no variable '{name}'")
            self._published[f"var.{name}"] = value
        self._started = True
        self._begin(t, signals or {}, events)
        self._faults.extend(f._replace(t=t) for f in self._prepare_faults)
        self._enter_path(None, target, t)
        self._chain(t)
        return self._end_tick(t, self._take_action_commands(_EMPTY))

    def tick(self, t: float, signals: Mapping[str, Any], events: Sequence[str] = ()
             ) -> TickResult:
        """Advance to time ``t`` with this tick's signals and external events."""
        if self._quiet and not events:
            # The fast path: most ticks of a mission have no events and fire nothing. When the
            # innermost state has only plain guards, check them here and, if none holds, return
            # the shared quiet result. Anything else takes the full path below.
            guards = self._fast_guards
            if guards is not None:
                env = self._env
                env.signals = signals
                env.t = t
                try:
                    for guard in guards:
                        if guard(env):
                            break
                    else:
                        return self._quiet_result
                except Exception:  # noqa: S110 - the full path evaluates it again and reports
                    pass
        if not self._started:
            raise RuntimeError("call start() before tick()")
        self._begin(t, signals, events)
        if self._finished is not None:
            self._pending.clear()
            return self._result(t, _EMPTY, unhandled=tuple(events))
        self._chain(t)
        commands = self._step_behavior(t) if self._finished is None else _EMPTY
        return self._end_tick(t, self._take_action_commands(commands))

    def force_outcome(self, state: str, outcome: str) -> None:
        """Make the behavior of ``state`` end with ``outcome`` the next time it steps (a test's
        injected outcome): it is stopped as if it had returned the outcome, and the outcome is
        handled as its own would be. ``outcome`` must be one the state's behavior declares or
        ``error``; an earlier forced outcome not yet taken is replaced."""
        st = self._states.get(state)
        if st is None or st.behavior is None:
            raise ValueError(f"state '{state}' runs no behavior")
        if outcome not in st.outcomes and outcome != "error":
            raise ValueError(f"the behavior of '{state}' has no outcome '{outcome}'")
        self._forced = (state, outcome)

    @property
    def forced_outcome(self) -> tuple[str, str] | None:
        """The injected outcome not yet taken, if any."""
        return self._forced

    def _take_action_commands(self, commands: Mapping[str, Any]) -> Mapping[str, Any]:
        """The tick's commands: its actions' (once), then the behavior's over them."""
        if not self._action_commands:
            return commands
        merged = {**self._action_commands, **commands}
        self._action_commands.clear()
        return merged

    def _end_tick(self, t: float, commands: Mapping[str, Any]) -> TickResult:
        if self._pending or self._ignored:
            unhandled = (*self._ignored, *self._pending)
            self._pending.clear()
            self._ignored.clear()
            return self._result(t, commands, unhandled=unhandled)
        return self._result(t, commands)

    def _dirty_records(self) -> bool:
        return bool(self._transitions or self._outcomes or self._faults or self._logs
                    or self._moves)

    def stop(self, t: float) -> TickResult:
        """Shut down: stop the running behavior (reason SHUTDOWN). The mission stays where it
        is; nothing else runs."""
        self._begin(t, self._env.signals, ())
        self._stop_behavior(StopReason.SHUTDOWN, t)
        return self._result(t, _EMPTY)

    # ------------------------------------------------------------------ tick parts
    def _begin(self, t: float, signals: Mapping[str, Any], events: Sequence[str]) -> None:
        self._t = t
        self._tick_no += 1
        env = self._env
        env.t = t
        if self._published:  # behaviors' signals join the adapter's in a table of our own
            table = self._table
            if signals is not table:
                table.clear()
                table.update(signals)
            table.update(self._published)
            env.signals = table
        else:
            env.signals = signals
        if self._emitted:
            self._pending.extend(self._emitted)
            self._emitted.clear()
        if events:
            self._pending.extend(events)
        self._offer = True
        if self._dirty:
            self._transitions.clear()
            self._outcomes.clear()
            self._faults.clear()
            self._logs.clear()
            self._moves.clear()
            self._dirty = False

    def _result(self, t: float, commands: Mapping[str, Any],
                unhandled: tuple[str, ...] = ()) -> TickResult:
        # Whether the next tick may take the fast path: nothing queued, no behavior running,
        # nothing to merge into the signal table, nothing recorded to clear.
        records = self._transitions or self._outcomes or self._faults or self._logs \
            or self._moves
        self._quiet = not (records or self._emitted or self._published or self._running
                           or self._finished is not None or not self._leaf or self._fault_keys)
        if self._quiet:
            plain = self._plain.get(self._leaf)
            if plain is None and self._leaf not in self._checks:
                self._checks_for(self._leaf)
                plain = self._plain.get(self._leaf)
            self._fast_guards = plain
            quiet = self._quiet_results.get(self._leaf)
            if quiet is None:
                quiet = self._quiet_results[self._leaf] = TickResult(self._active, _EMPTY)
            self._quiet_result = quiet
        if not records:
            return TickResult(self._active, commands, (), (), unhandled, (), (), self._finished)
        self._dirty = True
        return TickResult(self._active, commands, tuple(self._transitions),
                          tuple(self._outcomes), unhandled, tuple(self._faults),
                          tuple(self._logs), self._finished, tuple(self._moves))

    def _chain(self, t: float, fired: int = 0) -> None:
        """Fire enabled transitions until none is, at most ``max_chain`` of them in the tick
        (``fired`` already fired)."""
        if fired >= self.max_chain:
            self._runaway(t)
            return
        # Transitions count towards the bound; an event that nothing takes does not (there are
        # finitely many, each offered once).
        start = len(self._transitions) - fired
        while self._finished is None:
            entry = self._scan(t)
            if entry is not None:
                self._fire(entry, t)
            elif not self._settle(t):
                return
            if len(self._transitions) - start >= self.max_chain:
                self._runaway(t)
                return

    def _settle(self, t: float) -> bool:
        """After a scan found nothing: an outcome nobody handled, or an unhandled ``abort``.
        True when the scan must run again."""
        if self._outcome is not None:
            owner, outcome = self._outcome
            self._outcome = None
            if outcome in self._states[owner].failure_outcomes:
                self._to_safe(t, "unhandled_failure",
                              f"outcome '{outcome}' of '{owner}' is not handled", outcome=outcome)
            return True  # a success outcome nobody waits for is simply dropped
        if not self._pending:
            return False
        if not self._offer:
            # The eventless transitions have run to completion since the last event: offer
            # the next one (S5).
            self._offer = True
            return True
        event = self._pending.pop(0)  # offered, and nothing took it
        self._offer = False
        if event == ir.ABORT_EVENT and self._leaf not in self._safe_region:
            self._to_safe(t, "abort", "abort", event=ir.ABORT_EVENT)
            return True
        # Not taken (an abort inside the safe state changes nothing): reported as unhandled,
        # never dropped silently (S5, S17); the next event waits for the eventless ones.
        self._ignored.append(event)
        return True

    def _runaway(self, t: float) -> None:
        message = (f"{self.max_chain} transitions in one tick (a cycle of eventless "
                   "transitions?)")
        self._fault(t, self._leaf, "chain", message)
        if self._safe is None or self._leaf in self._safe_region:
            self._finish(ir.FinalKind.FAILURE)
            return
        self._to_safe(t, "fault", message)
        for _ in range(self.max_chain):  # the safe state gets one bounded chain of its own
            if self._finished is not None:
                return
            entry = self._scan(t)
            if entry is None:
                self._outcome = None
                return
            self._fire(entry, t)
            if self._finished is not None:
                return
        self._fault(t, self._leaf, "chain", "runaway transitions from the safe state too")
        self._finish(ir.FinalKind.FAILURE)

    def _scan(self, t: float) -> _Entry | None:
        leaf = self._leaf
        checks = self._checks.get(leaf)
        if checks is None:
            checks = self._checks_for(leaf)
        pending = self._pending
        current = pending[0] if pending and self._offer else None
        outcome = self._outcome
        env = self._env
        for e in checks:
            kind = e.kind
            if kind == _WHEN:
                if e.hold_s is None and not self._fault_keys:
                    try:  # the common case, inline: a plain guard that evaluates
                        if e.guard(env):  # type: ignore[misc]
                            return e
                        continue
                    except Exception:  # noqa: S110 - _guard below reports it
                        pass
                if self._guard(e, env, t):
                    return e
            elif kind == _AFTER:
                owner = e.owner
                # The tolerance absorbs float error: k/rate minus j/rate is not exact.
                if owner is not None and t - self._entered[owner] >= e.after_s - 1e-9:
                    return e
            elif kind == _EVENT:
                if e.event == current and current is not None and (
                        e.guard is None or self._guard(e, env, t)):
                    return e
            elif outcome is not None and outcome[0] == e.owner and outcome[1] == e.outcome:
                if e.guard is None or self._guard(e, env, t):
                    return e
        return None

    def _guard(self, e: _Entry, env: _Env, t: float) -> bool:
        guard = e.guard
        assert guard is not None
        try:
            value = guard(env)
        except Exception as exc:  # a missing signal, a division by zero: a fault, not a crash
            key = (e.name, type(exc).__name__)
            if key not in self._fault_keys:  # once per guard and kind, until it works again
                self._fault_keys.add(key)
                self._fault(t, e.owner or self._leaf, "guard",
                            f"guard of {e.name} failed: {type(exc).__name__}: {exc}")
            return False
        if self._fault_keys:
            self._fault_keys.discard((e.name, "SignalMissing"))
        if e.hold_s is None:
            return bool(value)
        if not value:
            self._timers.pop(e.name, None)
            return False
        since, last = self._timers.get(e.name, (t, -2))
        if last < self._tick_no - 1:
            since = t  # not held on the previous tick: the hold starts now
        self._timers[e.name] = (since, self._tick_no)
        return t - since >= e.hold_s - 1e-9

    def _fire(self, e: _Entry, t: float) -> None:
        source = self._leaf
        target = e.target
        exhausted = False
        if e.retry is not None:
            count = self._retries.get(e.name, 0)
            if count >= e.retry.max:
                target = e.retry.then
                exhausted = True
                self._retries[e.name] = 0
            else:
                self._retries[e.name] = count + 1
        if e.kind == _EVENT and e.event is not None:
            self._pending.pop(0)  # the offered event (S5): the next waits for the eventless
            self._offer = False
        outcome = None
        if e.kind == _OUTCOME:
            outcome = e.outcome
            self._outcome = None
        trigger = "interrupt" if e.owner is None else ("event", "outcome", "when", "after")[e.kind]
        owner = e.owner if e.owner is not None else source
        self._transition(owner, target, e.actions, t, keep=e.name,
                         history=e.history and not exhausted)
        self._transitions.append(TransitionRecord(
            t, source, self._leaf, trigger, e.name, e.event, outcome, e.recovery, exhausted))

    def _to_safe(self, t: float, trigger: str, reason: str, *, event: str | None = None,
                 outcome: str | None = None) -> None:
        source = self._leaf
        if self._safe is None or source in self._safe_region:
            self._logs.append((source, f"{reason}: no safe state to go to; the mission ends in "
                                       "failure"))
            self._stop_behavior(StopReason.FAULT, t)
            self._finish(ir.FinalKind.FAILURE)
            self._transitions.append(TransitionRecord(t, source, source, trigger, trigger,
                                                      event, outcome))
            return
        self._transition(source, self._safe, (), t, keep=None)
        self._transitions.append(TransitionRecord(t, source, self._leaf, trigger, trigger,
                                                  event, outcome, recovery=True))

    # ------------------------------------------------------------------ configuration changes
    def _transition(self, owner: str, target: str, actions: tuple[ir.Action, ...], t: float,
                    keep: str | None, history: bool = False) -> None:
        states = self._states
        domain = states[owner].parent
        while domain is not None and not target.startswith(domain + "."):
            domain = states[domain].parent
        if self._history_kinds:
            self._remember(domain)
        # exit inner → outer, down to (not including) the domain
        for name in reversed(self._active):
            if name == domain:
                break
            self._exit(name, t, keep)
        self._run_actions(actions, t, owner)  # "do" runs on behalf of the source
        self._enter_path(domain, target, t, history)

    def _remember(self, domain: str | None) -> None:
        """S27: each composite with history that the transition leaves (those below
        ``domain``) remembers its active child (shallow) or the innermost active state
        (deep), as the configuration is before any exit."""
        active = self._active
        below = domain is None
        for i, name in enumerate(active):
            if not below:
                below = name == domain
                continue
            kind = self._history_kinds.get(name)
            if kind is not None and i + 1 < len(active):
                self._remembered[name] = active[-1] if kind is ir.HistoryKind.DEEP \
                    else active[i + 1]

    def _exit(self, name: str, t: float, keep: str | None) -> None:
        running = self._running
        if running is not None and running.state == name:
            self._stop_behavior(StopReason.PREEMPTED, t)
        state = self._states[name]
        self._run_actions(state.exit, t, name)
        self._moves.append((False, name))
        if self._retries:
            for tid in self._retry_ids[name]:  # counters count consecutive firings of an edge
                if tid != keep:
                    self._retries.pop(tid, None)
        self._entered.pop(name, None)
        if self._outcome is not None and self._outcome[0] == name:
            self._outcome = None
        parent = state.parent
        self._set_leaf(parent)

    def _enter_path(self, domain: str | None, target: str, t: float,
                    history: bool = False) -> None:
        states = self._states
        path = []
        node: str | None = target
        while node is not None and node != domain:
            path.append(node)
            node = states[node].parent
        path.reverse()
        state = states[target]
        remembered = self._remembered.get(target) if history else None
        if remembered is not None:  # S27: down to what the history remembered, then defaults
            inner = []
            node = remembered
            while node is not None and node != target:
                inner.append(node)
                node = states[node].parent
            path.extend(reversed(inner))
            state = states[remembered]
        while state.kind is ir.StateKind.COMPOSITE and state.initial:
            path.append(state.initial)
            state = states[state.initial]
        for name in path:
            self._enter(name, t)
            if self._finished is not None:
                return

    def _enter(self, name: str, t: float) -> None:
        state = self._states[name]
        self._entered[name] = t
        self._moves.append((True, name))
        self._set_leaf(name)
        if self._timers:
            for tid in self._hold_ids[name]:
                self._timers.pop(tid, None)
        self._run_actions(state.enter, t, name)
        if state.kind is ir.StateKind.FINAL:
            if state.parent is None:
                self._finish(state.final or ir.FinalKind.SUCCESS)
            else:
                done = ir.COMPOSITE_DONE if state.final is ir.FinalKind.SUCCESS \
                    else ir.COMPOSITE_FAILED
                self._outcome = (state.parent, done)
                self._outcomes.append((state.parent, done))
            return
        if state.behavior is not None:
            self._start_behavior(state, t)

    def _set_leaf(self, name: str | None) -> None:
        if name is None:
            self._leaf, self._active = "", ()
            self._env.active_states = frozenset()
            self._env.entered = self._t
            return
        config = self._configs.get(name)
        if config is None:
            active = tuple(reversed(self.mission.ancestors(name)))
            config = self._configs[name] = (active, frozenset(active))
        self._leaf = name
        self._active, self._env.active_states = config
        self._env.entered = self._entered.get(name, self._t)

    def _finish(self, kind: ir.FinalKind) -> None:
        self._finished = kind
        self._outcome = None
        # Ending on a fault (a runaway chain) can leave a behavior started: stop it (S18).
        self._stop_behavior(StopReason.FAULT, self._t)

    # ------------------------------------------------------------------ behaviors
    def _behavior_class(self, name: str) -> type[Behavior]:
        cls = self._classes.get(name)
        if cls is None:
            cls = self._classes[name] = self.registry.get(name)
        return cls

    def _start_behavior(self, state: ir.State, t: float) -> None:
        assert state.behavior is not None
        try:
            cls = self._behavior_class(state.behavior)
            instance = cls()
        except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
            raise
        except BaseException as exc:
            self._fault(t, state.name, "load", f"behavior '{state.behavior}' could not be "
                        f"created: {type(exc).__name__}: {exc}", traceback.format_exc())
            self._error(state.name)
            return
        context = _Context(MappingProxyType(self._env.signals), state.name)
        context.t = t
        running = _Running(state.name, instance, cls, context)
        self._running = running
        try:
            instance.start(context, state.params, t)
        except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
            raise
        except BaseException as exc:
            self._fault(t, state.name, "start", f"behavior '{state.behavior}' raised in "
                        f"start(): {type(exc).__name__}: {exc}", traceback.format_exc())
            self._stop_behavior(StopReason.FAULT, t)
            self._error(state.name)

    def _error(self, state: str) -> None:
        self._outcome = (state, "error")
        self._outcomes.append((state, "error"))

    def _stop_behavior(self, reason: StopReason, t: float) -> None:
        running = self._running
        if running is None:
            return
        self._running = None
        try:
            running.instance.stop(reason)
        except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
            raise
        except BaseException as exc:  # the state is left all the same
            self._fault(t, running.state, "stop", f"behavior '{running.cls.name}' raised in "
                        f"stop(): {type(exc).__name__}: {exc}", traceback.format_exc())

    def _step_behavior(self, t: float) -> Mapping[str, Any]:
        running = self._running
        if running is None or running.state != self._leaf:
            return _EMPTY
        running.context.t = t
        if running.context.signals is not self._env.signals:
            # read-only: a behavior must not change what the adapter observed
            running.context.signals = MappingProxyType(self._env.signals)
        name = running.cls.name
        state = running.state
        if self._forced is not None and self._forced[0] == state:
            return self._forced_outcome(t, state, self._forced[1])
        try:
            result = running.instance.step(running.context, t)
        except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
            raise
        except BaseException as exc:
            self._fault(t, state, "step", f"behavior '{name}' raised in step(): "
                        f"{type(exc).__name__}: {exc}", traceback.format_exc())
            return self._behavior_failed(t, state)
        if type(result) is not StepResult and not isinstance(result, StepResult):
            self._fault(t, state, "result", f"behavior '{name}' returned {result!r}, "
                        "not a StepResult")
            return self._behavior_failed(t, state)
        status = result.status
        commands = result.commands
        if commands:
            problem = _check_commands(commands)
            if problem:
                self._fault(t, state, "commands", f"behavior '{name}' commanded {problem}")
                return self._behavior_failed(t, state)
        if result.signals:
            self._publish(running, result.signals, t)
        if status is Status.RUNNING:
            return commands
        if status not in self._states[state].outcomes:
            self._fault(t, state, "result", f"behavior '{name}' returned outcome {status!r}, "
                        f"which it does not declare")
            return self._behavior_failed(t, state)
        self._stop_behavior(StopReason.OUTCOME, t)
        outcome = str(status)
        self._outcome = (state, outcome)
        self._outcomes.append((state, outcome))
        self._chain(t)
        return commands if self._leaf == state and self._finished is None else _EMPTY

    def _forced_outcome(self, t: float, state: str, outcome: str) -> Mapping[str, Any]:
        self._forced = None
        self._stop_behavior(StopReason.OUTCOME, t)
        self._outcome = (state, outcome)
        self._outcomes.append((state, outcome))
        self._chain(t)
        return _EMPTY

    def _behavior_failed(self, t: float, state: str) -> Mapping[str, Any]:
        self._stop_behavior(StopReason.FAULT, t)
        self._error(state)
        self._chain(t)
        return _EMPTY

    def _publish(self, running: _Running, values: Mapping[str, Any], t: float) -> None:
        declared = {s.name for s in running.cls.publishes}
        for key, value in values.items():
            if key in declared:
                self._published[key] = value
            else:
                self._fault(t, running.state, "signals", f"behavior '{running.cls.name}' "
                            f"published '{key}', which it does not declare")

    # ------------------------------------------------------------------ actions and records
    def _run_actions(self, actions: tuple[ir.Action, ...], t: float, state: str) -> None:
        for action in actions:
            name = action.name
            if name == "log":
                self._logs.append((state, str(action.args)))
            elif name == "emit":
                self._emitted.append(str(action.args))
            elif name == "set":
                for var, value in action.args.items():
                    if isinstance(value, CheckedValue):  # an expression: its value now
                        try:
                            value = value.evaluate(self._env)
                        except Exception as exc:
                            self._fault(t, state, "action", f"set {var}: {exc}")
                            continue
                    self._set_variable(var, value)
            elif name == "clear":
                for var in ((action.args,) if isinstance(action.args, str) else action.args):
                    self._set_variable(var, self.mission.variables[var].value)
            elif name in self._command_actions:
                self._action_commands.update(self._command_actions[name](action.args))
            else:
                self._run_plugin_action(action, t, state)

    def _set_variable(self, name: str, value: Any) -> None:
        """S21: the new value is in this tick's table at once (a mission with variables always
        reads its own table, see _begin) and in every later one."""
        key = f"var.{name}"
        self._published[key] = value
        if self._env.signals is self._table:
            self._table[key] = value

    def _run_plugin_action(self, action: ir.Action, t: float, state: str) -> None:
        from missionlang.actions import actions

        try:
            spec = actions().get(action.name)
            run = getattr(spec, "run", None)
            if run is None:
                raise RuntimeError(f"action '{action.name}' has no run function")
            run(_Context(MappingProxyType(self._env.signals), state), action.args)
        except KeyboardInterrupt:  # Ctrl-C is the operator's, not a plugin fault
            raise
        except BaseException as exc:
            self._fault(t, state, "action", f"action '{action.name}' failed: "
                        f"{type(exc).__name__}: {exc}", traceback.format_exc())

    def _fault(self, t: float, state: str, where: str, message: str, detail: str = "") -> None:
        self._faults.append(Fault(t, state, where, message, detail))

    # ------------------------------------------------------------------ precomputation
    def _transition_entry(self, tr: ir.Transition) -> _Entry:
        guard = tr.guard
        return _Entry(
            kind=_KIND[tr.trigger], owner=tr.source, target=tr.target,
            guard=guard.evaluate if guard is not None else None,
            hold_s=guard.hold_s if guard is not None else None,
            event=tr.event, outcome=tr.outcome,
            after_s=tr.after_s if tr.after_s is not None else math.inf,
            actions=tr.actions, recovery=tr.recovery, retry=tr.retry, name=tr.id,
            history=tr.history)

    def _interrupt_entry(self, it: ir.Interrupt) -> tuple[_Entry, frozenset[str]]:
        guard = it.guard
        entry = _Entry(
            kind=_EVENT if it.event is not None else _WHEN, owner=None, target=it.target,
            guard=guard.evaluate if guard is not None else None,
            hold_s=guard.hold_s if guard is not None else None, event=it.event, outcome=None,
            after_s=math.inf, actions=it.actions, recovery=False, retry=None,
            name=f"interrupt#{it.index}", history=it.history)
        return entry, it.except_states

    def _checks_for(self, leaf: str) -> tuple[_Entry, ...]:
        if not leaf:
            return ()
        chain = self.mission.ancestors(leaf)
        # An interrupt is suspended in its except list and while its own target is active
        # (otherwise it would re-enter its target at every tick).
        entries = [e for e, excepted in self._interrupts
                   if not excepted.intersection(chain) and e.target not in chain]
        for name in chain:
            entries.extend(self._own[name])
        checks = self._checks[leaf] = tuple(entries)
        if all(e.kind == _WHEN and e.hold_s is None for e in checks):
            self._plain[leaf] = tuple(e.guard for e in checks)  # type: ignore[misc]
        return checks


def _check_commands(commands: object) -> str | None:
    """Why a behavior's commands are unusable, or None when they are fine."""
    if not isinstance(commands, Mapping):
        return f"{type(commands).__name__} instead of a mapping"
    for key, value in commands.items():
        if not isinstance(key, str):
            return f"a non-text key {key!r}"
        problem = _check_value(value)
        if problem:
            return f"{key}={problem}"
    return None


def _check_value(value: object, depth: int = 0) -> str | None:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return None
    if isinstance(value, (int, float)):
        return None if math.isfinite(value) else repr(value)
    if depth > 3:
        return "a structure nested too deeply"
    if isinstance(value, Mapping):
        for k, v in value.items():
            problem = _check_value(v, depth + 1)
            if problem:
                return f"{{{k}: {problem}}}"
        return None
    if isinstance(value, (list, tuple)):
        for v in value:
            problem = _check_value(v, depth + 1)
            if problem:
                return f"[{problem}]"
        return None
    try:  # numpy arrays and scalars, without importing numpy
        as_list = value.tolist()  # type: ignore[attr-defined]
    except AttributeError:
        return f"a {type(value).__name__}"
    return _check_value(as_list, depth + 1)


__all__ = ["Fault", "Interpreter", "TickResult", "TransitionRecord", "MAX_CHAIN"]


def _command_actions(mission: ir.Mission) -> dict[str, Callable[[Any], Mapping[str, Any]]]:
    """The command functions of the actions the mission uses that send adapter commands
    (looked up once, so a tick does not go to the registry)."""
    from missionlang.actions import actions

    names = {a.name for s in mission.states.values()
             for a in (*s.enter, *s.exit, *(x for tr in s.transitions for x in tr.actions))}
    names |= {a.name for i in mission.interrupts for a in i.actions}
    out: dict[str, Callable[[Any], Mapping[str, Any]]] = {}
    for name in names - {"log", "emit", "set", "clear"}:
        spec = actions().get(name)
        if spec.commands is not None:
            out[name] = spec.commands
    return out
