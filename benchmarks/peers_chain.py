"""The 12-state pick-and-place chain in the peers of bench_interpreter.py, and the floor.

Every system here runs THE SAME chain on the same input: states ``landed → arm_folding → … →
landing → landed`` (a cycle), one eventless transition out of each state, guarded by the float
signal ``progress`` crossing a threshold. The driver writes ``signals["progress"]`` (a plain dict
shared by every system, updated in place) once per tick, then ticks the system once.

The signal is a staircase ramp, the same for every system (see :func:`ramp`): it climbs by
``1 / ticks_per_state`` per tick from 0 to 12 and wraps to 0, and state ``k`` leaves when
``progress >= k + 1`` (``landing``, the last, leaves when the ramp wraps: ``progress < 1``). So
each state lasts exactly ``ticks_per_state`` ticks, and a state just entered never sees its own
guard true on the tick it was entered: the chain is the same under run-to-completion semantics
that chain eventless transitions within one tick (missionlang's) and under one-transition-per-tick
semantics (all the peers). A single ``progress >= 1.0`` on every state would chain through the
whole cycle in one tick in missionlang.

Systems (each with ``reset()``, ``run(values, times)`` — the timed loop — and ``trace(values,
times)``, the state after each tick):

- :class:`TableChain`, the floor: ``{state: (guard, next_state)}`` and a loop doing one dict
  lookup and one guard call per tick.
- :class:`TransitionsChain`: ``transitions.Machine`` with one ``tick`` trigger whose transition out
  of each state has the guard as its condition.
- :class:`PyTreesChain`: a ``py_trees.trees.BehaviourTree`` ticked with ``tree.tick()``, in two
  structures: ``"selector"`` (library composites only: a selector over one sequence per state,
  ``[in state?, guard, go to next]``) and ``"indexed"`` (a small custom composite that ticks only
  the active state's ``[guard, go to next]`` sequence).

The peers share one guard implementation (:class:`AtLeast` / :class:`Below`: a bound method
reading ``signals["progress"]``), so they differ only in their dispatch.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from importlib import metadata
from typing import Any, Protocol

STATES: tuple[str, ...] = (
    "landed", "arm_folding", "taking_off", "hovering", "waiting_for_pick", "pre_pick", "pick",
    "post_pick", "pre_place", "place", "post_place", "landing",
)
NEXT: dict[str, str] = {s: STATES[(k + 1) % len(STATES)] for k, s in enumerate(STATES)}
INITIAL = STATES[0]
SIGNAL = "progress"

Signals = dict[str, float]


def threshold(state: str) -> tuple[str, float]:
    """The guard of the transition out of ``state``: (operator, constant) on ``progress``."""
    k = STATES.index(state)
    return (">=", float(k + 1)) if k + 1 < len(STATES) else ("<", 1.0)


def guard_text(state: str) -> str:
    """The guard of the transition out of ``state`` as missionlang text."""
    op, value = threshold(state)
    return f"{SIGNAL} {op} {value!r}"


def ramp(n_ticks: int, ticks_per_state: int) -> list[float]:
    """``progress`` at each tick: ``((i + 1) mod (12 n)) / n`` with ``n = ticks_per_state``.

    Starting in ``landed``, the first transition fires at tick ``n - 1`` and every ``n`` ticks
    after that; with ``n = 1`` every tick transitions. Values are exact multiples of ``1 / n``
    computed by one division, so ``(k n) / n == k`` exactly and no threshold is missed.
    """
    period = len(STATES) * ticks_per_state
    return [((i + 1) % period) / ticks_per_state for i in range(n_ticks)]


def expected_trace(values: Sequence[float]) -> list[str]:
    """The reference: the state after each tick, computed with no framework at all."""
    state, out = INITIAL, []
    for v in values:
        op, c = threshold(state)
        if (v >= c) if op == ">=" else (v < c):
            state = NEXT[state]
        out.append(state)
    return out


class AtLeast:
    """Guard ``progress >= value`` reading the shared signal dict."""

    __slots__ = ("signals", "value")

    def __init__(self, signals: Signals, value: float) -> None:
        self.signals = signals
        self.value = value

    def check(self) -> bool:
        return self.signals[SIGNAL] >= self.value


class Below:
    """Guard ``progress < value`` reading the shared signal dict."""

    __slots__ = ("signals", "value")

    def __init__(self, signals: Signals, value: float) -> None:
        self.signals = signals
        self.value = value

    def check(self) -> bool:
        return self.signals[SIGNAL] < self.value


def guards(signals: Signals) -> dict[str, Callable[[], bool]]:
    """One bound-method guard per state, reading ``signals``."""
    out: dict[str, Callable[[], bool]] = {}
    for s in STATES:
        op, value = threshold(s)
        out[s] = (AtLeast(signals, value) if op == ">=" else Below(signals, value)).check
    return out


class ChainSystem(Protocol):
    key: str  # its name in bench_interpreter.py's JSON keys
    name: str
    version: str
    signals: Signals

    def reset(self) -> None: ...

    def run(self, values: Sequence[float], times: Sequence[float]) -> None: ...

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]: ...


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


class TableChain:
    """The floor: a plain dict ``{state: (guard, next_state)}``, one lookup and one call a tick."""

    name = "plain dict table (floor)"
    key = "table"
    version = "-"

    def __init__(self, signals: Signals) -> None:
        self.signals = signals
        g = guards(signals)
        self.table: dict[str, tuple[Callable[[], bool], str]] = {
            s: (g[s], NEXT[s]) for s in STATES}
        self.state = INITIAL

    def reset(self) -> None:
        self.state = INITIAL

    def run(self, values: Sequence[float], times: Sequence[float]) -> None:
        signals, table, state = self.signals, self.table, self.state
        for v in values:
            signals[SIGNAL] = v
            guard, nxt = table[state]
            if guard():
                state = nxt
        self.state = state

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]:
        out = []
        for v in values:
            self.run((v,), ())
            out.append(self.state)
        return out


class TransitionsChain:
    """pytransitions: ``Machine(model, states, transitions, initial, auto_transitions=False)``.

    The fastest honest configuration of the core ``Machine`` (no extensions): no auto
    ``to_<state>`` triggers (they cost nothing per tick, but the Machine is leaner without them),
    ``send_event=False`` (conditions called with no arguments, no ``EventData`` passed to them),
    ``queued=False``, no callbacks. One trigger ``tick``; its only transition out of each state has
    that state's guard (a bound method) as its condition, so a tick tries exactly one condition.
    """

    name = "pytransitions Machine"
    key = "transitions"

    def __init__(self, signals: Signals) -> None:
        from transitions import Machine

        self.version = _version("transitions")
        self.signals = signals
        g = guards(signals)
        spec = [{"trigger": "tick", "source": s, "dest": NEXT[s], "conditions": g[s]}
                for s in STATES]
        self.model = _TransitionsModel()
        self.machine = Machine(model=self.model, states=list(STATES), transitions=spec,
                               initial=INITIAL, auto_transitions=False, send_event=False,
                               queued=False, ignore_invalid_triggers=False)

    def reset(self) -> None:
        self.machine.set_state(INITIAL, model=self.model)

    def run(self, values: Sequence[float], times: Sequence[float]) -> None:
        signals, tick = self.signals, self.model.tick
        for v in values:
            signals[SIGNAL] = v
            tick()

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]:
        out = []
        for v in values:
            self.run((v,), ())
            out.append(self.model.state)
        return out


class _TransitionsModel:
    """The model the Machine decorates with ``state`` and ``tick``."""

    state: str
    tick: Callable[[], bool]  # set by the Machine: the trigger


class _Active:
    """The chain's state, shared by the behaviours of the py_trees tree."""

    __slots__ = ("state",)

    def __init__(self) -> None:
        self.state = INITIAL


class PyTreesChain:
    """py_trees: a ``BehaviourTree`` ticked once per tick.

    Leaves are ordinary ``Behaviour`` subclasses with ``update()``: a condition (SUCCESS when the
    guard holds, else FAILURE), an ``InState`` check and a ``GoTo`` action writing the shared
    active state. The guard reads the shared signal dict, not the blackboard: a blackboard
    client's key lookup and access checks would add their own cost to every read, and the point is
    the tree's dispatch. ``structure`` is ``"selector"`` or ``"indexed"`` (module docstring).
    ``tick`` is ``"tree"`` (``tree.tick()``: the ``BehaviourTree`` with its handlers and visitor
    passes, which walks the whole tree after the tick) or ``"root"`` (``root.tick_once()``: the
    behaviours alone, no tree around them).
    """

    def __init__(self, signals: Signals, structure: str = "indexed", tick: str = "tree") -> None:
        import py_trees

        self.version = _version("py_trees")
        self.signals = signals
        self.structure = structure
        how = "tree.tick()" if tick == "tree" else "root.tick_once()"
        self.name = f"py_trees ({structure}, {how})"
        # The main figure is the indexed tree with tree.tick(); the others are extra rows.
        self.key = "py_trees" + ("" if structure == "indexed" else f"_{structure}") + (
            "" if tick == "tree" else "_tick_once")
        self.active = _Active()
        root = _py_trees_root(py_trees, self.active, guards(signals), structure)
        self.tree = py_trees.trees.BehaviourTree(root)
        if tick == "tree":
            self._tick: Callable[[], None] = self.tree.tick
        elif tick == "root":
            self._tick = root.tick_once
        else:
            raise ValueError(f"unknown py_trees tick {tick!r}")

    def reset(self) -> None:
        self.active.state = INITIAL

    def run(self, values: Sequence[float], times: Sequence[float]) -> None:
        signals, tick = self.signals, self._tick
        for v in values:
            signals[SIGNAL] = v
            tick()

    def trace(self, values: Sequence[float], times: Sequence[float]) -> list[str]:
        out = []
        for v in values:
            self.run((v,), ())
            out.append(self.active.state)
        return out


def _py_trees_root(py_trees: Any, active: _Active, g: dict[str, Callable[[], bool]],
                   structure: str) -> Any:
    """The root behaviour of the chain's tree (py_trees is imported only when it is used)."""
    Behaviour, Status = py_trees.behaviour.Behaviour, py_trees.common.Status
    composites = py_trees.composites

    class Guard(Behaviour):  # type: ignore[misc]
        def __init__(self, name: str, check: Callable[[], bool]) -> None:
            super().__init__(name)
            self.check = check

        def update(self) -> Any:
            return Status.SUCCESS if self.check() else Status.FAILURE

    class InState(Behaviour):  # type: ignore[misc]
        def __init__(self, state: str) -> None:
            super().__init__(f"in {state}?")
            self.state = state

        def update(self) -> Any:
            return Status.SUCCESS if active.state == self.state else Status.FAILURE

    class GoTo(Behaviour):  # type: ignore[misc]
        def __init__(self, state: str) -> None:
            super().__init__(f"go to {state}")
            self.state = state

        def update(self) -> Any:
            active.state = self.state
            return Status.SUCCESS

    class StateSwitch(composites.Composite):  # type: ignore[misc]
        """Ticks only the branch of the active state (its children in STATES order).

        Written like the library's own composites: ``tick()`` is a generator that yields the
        nodes ticked below it, then itself; the branch that ran last is stopped when another
        takes over, and the switch takes the status of the branch it ticked.
        """

        index = {s: k for k, s in enumerate(STATES)}

        def tick(self) -> Iterator[Any]:
            if self.status != Status.RUNNING:
                self.initialise()
            child = self.children[self.index[active.state]]
            if self.current_child is not None and self.current_child is not child:
                self.current_child.stop(Status.INVALID)
            self.current_child = child
            yield from child.tick()
            self.status = child.status
            yield self

        def update(self) -> Any:
            return self.status

    if structure == "selector":
        return composites.Selector("chain", memory=False, children=[
            composites.Sequence(s, memory=False, children=[
                InState(s), Guard(guard_text(s), g[s]), GoTo(NEXT[s])]) for s in STATES])
    if structure == "indexed":
        return StateSwitch("chain", children=[
            composites.Sequence(s, memory=False, children=[
                Guard(guard_text(s), g[s]), GoTo(NEXT[s])]) for s in STATES])
    raise ValueError(f"unknown py_trees structure {structure!r}")


def peers(signals: Signals) -> list[ChainSystem]:
    """The peers that are installed, and the floor, all reading ``signals``."""
    out: list[ChainSystem] = [TableChain(signals)]
    try:
        out.append(TransitionsChain(signals))
    except ImportError:
        pass
    try:
        out.append(PyTreesChain(signals, "indexed", "tree"))
        out.append(PyTreesChain(signals, "selector", "tree"))
        out.append(PyTreesChain(signals, "indexed", "root"))
    except ImportError:
        pass
    return out
