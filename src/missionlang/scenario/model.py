"""What a scenario file says, resolved against its mission: times, timeline steps,
expectations. Plain frozen data; loading is in ``load``, running in ``run``, judging in
``judge``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from missionlang import ir
from missionlang.faults import Fault


@dataclass(frozen=True)
class TimeRef:
    """A time in a scenario: ``plus_s`` seconds after the start (``state`` None), or after the
    ``entry``-th (1-based) entry into, or exit from, ``state``."""

    plus_s: float
    state: str | None = None
    edge: str = "entered"  # entered | exited
    entry: int = 1

    @property
    def absolute(self) -> bool:
        return self.state is None

    def describe(self) -> str:
        if self.state is None:
            return f"{self.plus_s:g} s"
        nth = "" if self.entry == 1 else f" (entry {self.entry})"
        return f"{self.plus_s:g} s after '{self.state}' is {self.edge}{nth}"


@dataclass(frozen=True)
class Step:
    at: TimeRef
    event: str | None
    values: Mapping[str, Any] | None
    until: TimeRef | None
    line: int
    fault: Fault | None = None
    outcome: str | None = None  # an injected outcome of the behavior of ``state``
    state: str | None = None

    @property
    def at_s(self) -> float:  # the absolute time of an absolute step (sorting, faults)
        return self.at.plus_s


@dataclass(frozen=True)
class Expectation:
    """One expectation. ``kind``: entered, never, final, final_state, signal, sequence,
    active, running, unhandled, fault, command, task."""

    kind: str
    line: int
    state: str | None = None
    states: tuple[str, ...] = ()  # a sequence
    count: int | None = None  # exactly this many (entries, drops, faults, commands)
    never: bool = False  # with unhandled, fault, command: none at all
    at: TimeRef | None = None  # with active, running
    window: tuple[TimeRef, TimeRef] | None = None
    final: str | None = None
    task: str | None = None  # done | not_done: the world's ground truth at the end
    running: bool = True
    signal: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    event: str | None = None  # unhandled: this event (None: any)
    where: str | None = None  # fault: this kind of plugin fault (None: any)
    matching: str | None = None  # fault: text in its message
    command: str | None = None
    value: Any = None
    has_value: bool = False
    description: str = ""

    def _span(self) -> str:
        if not self.window:
            return ""
        lo, hi = self.window
        return f" within [{lo.describe()}, {hi.describe()}]"

    def _times(self) -> str:
        if self.never:
            return " never"
        if self.count is not None:
            return f" {self.count} time{'s' * (self.count != 1)}"
        return ""

    def describe(self) -> str:
        span = self._span()
        k = self.kind
        if k == "entered" and self.count is not None:
            return f"state '{self.state}' is entered{self._times()}{span}"
        if k == "entered":
            return f"state '{self.state}' is entered{span}"
        if k == "sequence":
            return f"states {' → '.join(self.states)} are entered in this order{span}"
        if k == "active":
            assert self.at is not None
            return f"state '{self.state}' is active at {self.at.describe()}"
        if k == "running":
            assert self.at is not None
            return f"the mission is {'still running' if self.running else 'finished'} " \
                f"at {self.at.describe()}"
        if k == "never":
            return f"state '{self.state}' is never entered{span}"
        if k == "final":
            return f"the mission ends in {self.final}"
        if k == "final_state":
            return f"the mission ends in state '{self.state}'"
        if k == "task":
            return "the world's ground truth has the task " + \
                ("done" if self.task == "done" else "not done")
        if k == "unhandled":
            what = f"event '{self.event}'" if self.event else "an event"
            times = self._times() or " at least once"
            return f"{what} is dropped unhandled{times}{span}"
        if k == "fault":
            what = f"a '{self.where}' fault" if self.where else "a plugin fault"
            if self.state:
                what += f" in '{self.state}'"
            if self.matching:
                what += f" saying '{self.matching}'"
            return f"{what} is reported{self._times() or ' at least once'}{span}"
        if k == "command":
            what = f"'{self.command}'" + (f" = {self.value!r}" if self.has_value else "")
            return f"command {what} is sent{self._times() or ' at least once'}{span}"
        bounds = " and ".join(b for b in (
            f">= {self.minimum:g}" if self.minimum is not None else "",
            f"<= {self.maximum:g}" if self.maximum is not None else "") if b)
        return f"signal '{self.signal}' stays {bounds}{span}"


@dataclass(frozen=True)
class Scenario:
    name: str
    file: str
    mission: ir.Mission
    adapter: str | None
    world: Path | None
    seed: int
    until_s: float
    signals: Mapping[str, Any]
    timeline: tuple[Step, ...]
    expect: tuple[Expectation, ...]
    start_in: str | None = None
    variables: Mapping[str, float | bool] = field(default_factory=dict)


@dataclass
class ScenarioResult:
    name: str
    file: str
    passed: bool
    failures: list[str] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    ticks: int = 0
    final_state: str = ""
    outcome: str = "running"
    trace: list[tuple[float, str, str, str]] = field(default_factory=list)
    expectations: int = 0
    fired: list[str] = field(default_factory=list)  # transition ids, for coverage
    notes: list[str] = field(default_factory=list)  # not failures: steps past the end
    truth: Mapping[str, Any] = field(default_factory=dict)  # Adapter.task_truth at the end
