"""Mission IR: the compiled mission as frozen dataclasses. Pure data; it runs nothing.

Every value is in SI units, every state reference is resolved to a qualified state name
(``outer.inner``), every guard is compiled to a callable, and every element remembers where it
was written (file, line, column) so later stages (interpreter, linter, graph) can point back at
the source. Imports only the guard and unit types; must not import the compiler or later stages.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any

EMPTY: Mapping[str, Any] = MappingProxyType({})


def frozen_map(d: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return MappingProxyType(dict(d or {}))


@dataclass(frozen=True)
class Origin:
    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class TriggerKind(str, Enum):
    EVENT = "event"
    OUTCOME = "outcome"
    WHEN = "when"
    AFTER = "after"


class StateKind(str, Enum):
    SIMPLE = "simple"  # runs at most one behavior
    COMPOSITE = "composite"  # holds child states (written inline or bound with 'use')
    FINAL = "final"


class FinalKind(str, Enum):
    SUCCESS = "success"
    FAILURE = "failure"


class HistoryKind(str, Enum):
    """What a composite state remembers when it is left (``history:``, S27)."""

    SHALLOW = "shallow"  # its active child
    DEEP = "deep"  # its innermost active state


# Outcomes a composite state produces when one of its final children is reached.
COMPOSITE_DONE = "done"
COMPOSITE_FAILED = "failed"
ABORT_EVENT = "abort"


@dataclass(frozen=True)
class Guard:
    """A compiled guard: ``evaluate(env) -> bool``; ``hold_s`` set for ``EXPR for DURATION``."""

    text: str
    evaluate: Callable[[Any], bool] = field(compare=False, repr=False)
    hold_s: float | None
    signals: frozenset[str]
    states: frozenset[str]
    origin: Origin


@dataclass(frozen=True)
class Action:
    name: str
    args: Any
    origin: Origin


@dataclass(frozen=True)
class Retry:
    max: int
    then: str


@dataclass(frozen=True)
class Transition:
    source: str
    index: int
    trigger: TriggerKind
    target: str
    event: str | None = None
    outcome: str | None = None
    guard: Guard | None = None
    after_s: float | None = None
    actions: tuple[Action, ...] = ()
    recovery: bool = False
    retry: Retry | None = None
    description: str = ""
    origin: Origin = Origin("", 0, 0)
    history: bool = False  # 'to: TARGET.history': re-enter what TARGET remembers (S27)

    @property
    def id(self) -> str:
        return f"{self.source}#{self.index}"


@dataclass(frozen=True)
class Interrupt:
    index: int
    target: str
    guard: Guard | None = None
    event: str | None = None
    except_states: frozenset[str] = frozenset()
    actions: tuple[Action, ...] = ()
    description: str = ""
    origin: Origin = Origin("", 0, 0)
    resume: bool = False  # a pause, not a safety exit: the mission goes on (lint L013)
    history: bool = False  # 'to: TARGET.history' (S27)


@dataclass(frozen=True)
class State:
    name: str  # qualified: outer.inner
    short_name: str
    parent: str | None
    kind: StateKind
    behavior: str | None = None
    params: Mapping[str, Any] = field(default_factory=lambda: EMPTY)
    outcomes: tuple[str, ...] = ()
    failure_outcomes: tuple[str, ...] = ()
    enter: tuple[Action, ...] = ()
    exit: tuple[Action, ...] = ()
    transitions: tuple[Transition, ...] = ()
    children: tuple[str, ...] = ()
    initial: str | None = None
    final: FinalKind | None = None
    used_file: str | None = None  # the sub-mission file bound with 'use:'
    description: str = ""
    origin: Origin = Origin("", 0, 0)
    history: HistoryKind | None = None  # a composite's 'history:' (S27)

    @property
    def depth(self) -> int:
        return self.name.count(".")


@dataclass(frozen=True)
class Param:
    name: str
    value: Any  # SI float for quantities
    unit: str  # SI unit of the value, "" when not a quantity
    description: str = ""
    overridden: bool = False
    origin: Origin = Origin("", 0, 0)


@dataclass(frozen=True)
class Variable:
    """A mission variable: read as the signal ``var.<name>``, written by the ``set`` and
    ``clear`` actions. ``value`` is the initial value (SI float, or bool)."""

    name: str
    value: float | bool
    unit: str  # SI unit of a number ("" when dimensionless or a bool)
    origin: Origin = Origin("", 0, 0)


@dataclass(frozen=True)
class Mission:
    name: str
    file: str
    description: str
    rate_hz: float
    adapter: str | None
    world: str | None  # absolute path
    params: Mapping[str, Param]
    events: Mapping[str, str]
    initial: str
    safe_state: str | None
    interrupts: tuple[Interrupt, ...]
    states: Mapping[str, State]  # every state, by qualified name, in document order
    top_level: tuple[str, ...]
    signals_used: frozenset[str]
    files: tuple[str, ...]  # the root file and every sub-mission it uses
    variables: Mapping[str, Variable] = field(default_factory=dict)
    # For the linter: every param declaration (file, name, where), the (file, name) pairs a
    # $reference used, and where each event was declared.
    params_declared: tuple[tuple[str, str, Origin], ...] = ()
    params_used: frozenset[tuple[str, str]] = frozenset()
    event_origins: Mapping[str, Origin] = field(default_factory=dict)
    # events: {NAME: {ignore: [...]}}: the states (children included) that drop it on purpose
    event_ignores: Mapping[str, frozenset[str]] = field(default_factory=dict)

    def state(self, name: str) -> State:
        return self.states[name]

    def transitions(self) -> tuple[Transition, ...]:
        return tuple(t for s in self.states.values() for t in s.transitions)

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and its enclosing states, innermost first."""
        out = []
        current: str | None = name
        while current is not None:
            out.append(current)
            current = self.states[current].parent
        return tuple(out)

    def history_leaves(self, name: str) -> tuple[str, ...]:
        """The states a transition to ``name.history`` can enter, in document order: the
        default entry (``leaf_of``) and every state the history could have remembered (each
        child's default entry for shallow history, every non-composite descendant for deep)."""
        state = self.states[name]
        out = [self.leaf_of(name)]
        prefix = name + "."
        if state.history is HistoryKind.DEEP:
            out += [n for n, s in self.states.items() if n.startswith(prefix)
                    and s.kind is not StateKind.COMPOSITE]
        else:
            out += [self.leaf_of(c) for c in state.children]
        return tuple(dict.fromkeys(out))

    def leaf_of(self, name: str) -> str:
        """The state actually entered when ``name`` is the target (initial children followed)."""
        state = self.states[name]
        while state.kind is StateKind.COMPOSITE and state.initial:
            state = self.states[state.initial]
        return state.name
