"""The adapter interface: how the runner talks to a platform (a simulation, a log, hardware).

An adapter is small on purpose (docs/adapters.md). It says what it publishes (``signals()``, a
signal catalogue: the standard one or a subset of it, plus its own), what it accepts
(``capabilities()``: the command names it understands), and then, once per tick,
``observe(t)`` brings the platform to mission time ``t`` (a simulation integrates up to ``t``
with the last commands; hardware reads its latest sensor values) and returns SI signal values,
and ``command(t, commands)`` hands it what the active behavior asked for. ``close()`` ends it.
``poll_events(t)`` lets a platform raise events of its own (an RC switch, a button, a recorded
event on replay); the default raises none.

``schedule_faults(faults)`` hands a simulated platform the faults it is to suffer (a scenario's
``fault`` steps); ``fault_kinds`` says which kinds it can (missionlang.faults).
``last_resort()`` gives what lands the vehicle when a run would leave it flying under nobody's
control (missionlang.adapters.last_resort).

Imports only the signal and fault declarations; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Collection, Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, ClassVar

from missionlang.adapters.last_resort import (
    POSITION_LANDING_COMMANDS,
    LastResort,
    PositionLanding,
)
from missionlang.estimation.health import HEALTH_SIGNALS
from missionlang.faults import Fault, fault_problems
from missionlang.signals import SignalCatalogue

__all__ = ["COMMAND_RANGES", "INTERPRETER_SIGNALS", "Adapter", "AdapterError",
           "CommandRejected", "check_adapter_class", "range_problem", "truth_agrees",
           "truth_for", "truth_text"]

# Signals the runtime itself sets every tick — the interpreter's clock (t, state.time_s) and
# the runner's health monitor (<sensor>.healthy, S25); an adapter never publishes them.
INTERPRETER_SIGNALS: frozenset[str] = frozenset({"t", "state.time_s", *HEALTH_SIGNALS})


#: The range (inclusive) each number of a standard command must be in; a command outside it is
#: rejected (a ``command`` fault in the run) rather than clamped silently: a thrust of 1e308 is
#: a bug in the behavior that sent it. Keys: a command, or ``command.field`` for a mapping's.
COMMAND_RANGES: Mapping[str, tuple[float, float]] = {
    "rpyt.roll_rad": (-math.pi / 2, math.pi / 2),
    "rpyt.pitch_rad": (-math.pi / 2, math.pi / 2),
    "rpyt.yaw_rate_rad_s": (-10.0, 10.0),
    "rpyt.thrust_normalised": (0.0, 100.0),
    "position_setpoint": (-1e4, 1e4),
    "velocity_setpoint": (-50.0, 50.0),
    "yaw_setpoint": (-1e3, 1e3),
    "arm_joint_velocity": (-10.0, 10.0),
    "arm_cartesian": (-5.0, 5.0),
    "arm_joints": (-2 * math.pi, 2 * math.pi),
}


def range_problem(key: str, value: Any) -> str | None:
    """What is out of :data:`COMMAND_RANGES` in the command ``key: value`` (None when nothing
    is, or when the value is not numbers at all: the adapter's own check names that)."""
    def check(name: str, number: Any) -> str | None:
        bounds = COMMAND_RANGES.get(name)
        if bounds is None or isinstance(number, bool) or not isinstance(number, (int, float)):
            return None
        if not bounds[0] <= number <= bounds[1]:
            return (f"{name} {number:g} is outside its range [{bounds[0]:g}, {bounds[1]:g}]; "
                    "the command is rejected")
        return None

    if isinstance(value, Mapping):
        for field, number in value.items():
            problem = check(f"{key}.{field}", number)
            if problem:
                return problem
        return None
    if isinstance(value, (list, tuple)):
        for number in value:
            problem = check(key, number)
            if problem:
                return problem
        return None
    return check(key, value)


class AdapterError(Exception):
    """A problem a user can fix: a missing world or log file, a bad option, a replay that has
    no data for the asked time. The CLI prints it (with the hint) instead of a traceback."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint


class CommandRejected(AdapterError):
    """Raised by ``command`` when some commands of a tick were malformed; the others were
    applied. The runner logs each problem as a fault and the run goes on."""

    def __init__(self, problems: Sequence[str]):
        super().__init__("; ".join(problems))
        self.problems = tuple(problems)


class Adapter(ABC):
    """Base class of platform adapters; subclasses set ``name`` and implement the methods.

    Every adapter takes the same keyword options, so the runner and the CLI can build any of
    them the same way: ``seed`` (for any randomness), ``world`` (a world file, or for ``replay``
    the recorded run log), ``rate_hz`` (the mission's tick rate) and ``events`` (the names of the
    events the mission declares, for adapters that raise events of their own).
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    #: The kinds of missionlang.faults.FAULT_KINDS this adapter can inject.
    fault_kinds: ClassVar[frozenset[str]] = frozenset()
    #: The other adapters whose world files this one reads too, each with that adapter's
    #: default world (the kinematic double reads the sim's): a mission's ``world:``, meant for
    #: the adapter it names, goes to this one, and without one, that adapter's default.
    reads_worlds_of: ClassVar[Mapping[str, Path | None]] = {}
    #: Whether a vehicle flies on this platform (the replay of a log flies nothing): a run that
    #: ends with it in the air under nobody's control hands it to :meth:`last_resort`.
    flies: ClassVar[bool] = True

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = ()) -> None:
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise AdapterError(f"adapter '{self.name}': rate_hz must be a positive number, "
                               f"got {rate_hz!r}")
        self.seed = int(seed)
        self.world = Path(world) if world is not None else None
        self.rate_hz = float(rate_hz)
        self.events = frozenset(events)

    @abstractmethod
    def signals(self) -> SignalCatalogue:
        """The signals ``observe`` returns, with types and SI units."""

    @abstractmethod
    def capabilities(self) -> frozenset[str]:
        """The command names ``command`` understands; the runner reports any other as a fault
        and does not pass it on."""

    @abstractmethod
    def observe(self, t: float) -> Mapping[str, Any]:
        """Bring the platform to mission time ``t`` (never earlier than the last call) and
        return the signal values, in SI units."""

    @abstractmethod
    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        """Apply this tick's commands. An empty mapping means "keep doing what you were told
        last": setpoints hold until replaced."""

    def _repeat_or_check(self, last: tuple[float, dict[str, Any]] | None, t: float
                         ) -> dict[str, Any] | None:
        """The rule every simulated platform keeps: asked twice for one time, the same answer
        (no new noise); asked for an earlier time, an error. Returns the repeated answer, or
        None when ``t`` is new."""
        if last is None:
            return None
        last_t, values = last
        if t == last_t:
            return dict(values)
        if t < last_t:
            raise AdapterError(f"{self.name}: observe({t!r}) is earlier than the last "
                               f"observation at {last_t!r}; time only moves forward")
        return None

    def schedule_faults(self, faults: Sequence[Fault]) -> None:
        """Take faults to inject at their times (before the run, or at least before each
        one's start). Raises AdapterError for a malformed fault or one this adapter cannot
        inject (with no ``fault_kinds``, that is every fault); subclasses that support
        faults call :meth:`_check_faults` and keep them."""
        self._check_faults(faults)

    def _check_faults(self, faults: Sequence[Fault]) -> None:
        for fault in faults:
            problems = fault_problems(fault)
            if problems:
                raise AdapterError(f"{self.name}: " + "; ".join(problems))
            if fault.kind not in self.fault_kinds:
                supported = ", ".join(sorted(self.fault_kinds)) or "none"
                raise AdapterError(
                    f"adapter '{self.name}' cannot inject the fault '{fault.kind}'",
                    f"faults it supports: {supported}; the sim adapter supports all")

    def chance_faults(self) -> Mapping[str, int]:
        """What the world's own probabilities have injected so far, by name (counts; the
        scheduled faults are the runner's record). A campaign reports them beside its rates,
        so a reader sees the faults the recovery met. Empty for a platform without any."""
        return {}

    def last_resort(self) -> LastResort | None:
        """A fresh last resort for this vehicle (docs/semantics.md S24): the generic
        :class:`~missionlang.adapters.last_resort.PositionLanding` when the adapter has a
        position loop, else None (the runner then reports the vehicle left flying).
        A real platform overrides it with its autopilot's own land mode."""
        capabilities = self.capabilities()
        if POSITION_LANDING_COMMANDS <= capabilities:
            return PositionLanding(disarm="motors" in capabilities)
        return None

    def task_truth(self) -> Mapping[str, Any]:
        """The platform's own ground truth of the task, where it knows one (a simulation): what
        a campaign checks a mission's reported success against. ``packages`` and
        ``packages_on_slots``, ``sensor_on_wall``; empty (nothing known) by default."""
        return {}

    def poll_events(self, t: float) -> Sequence[str]:
        """Events the platform raises at ``t`` (delivered to the mission with the others)."""
        return ()

    def close(self) -> None:
        """Release the platform; called once, also after a fault or Ctrl-C."""
        return None

    def __enter__(self) -> Adapter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def check_adapter_class(obj: Any) -> str | None:
    """Why ``obj`` cannot be registered as an adapter, or None (the registry's check)."""
    if not (isinstance(obj, type) and issubclass(obj, Adapter)):
        return "it is not a subclass of missionlang.adapters.base.Adapter"
    if not obj.name or not obj.name.isidentifier():
        return "its 'name' must be a non-empty identifier"
    return None


def truth_agrees(truth: Mapping[str, Any] | None) -> bool:
    """Whether the platform's ground truth (``Adapter.task_truth``) confirms the task done:
    every package on its slot, the sensor on the wall; True when it knows nothing."""
    if not truth:
        return True
    if "packages_on_slots" in truth and truth["packages_on_slots"] < truth.get("packages", 0):
        return False
    return truth.get("sensor_on_wall", True) is True


def truth_text(truth: Mapping[str, Any]) -> str:
    """The ground truth in words: ``2 of 3 packages on their slots``, ``the sensor not on the
    wall``."""
    parts = []
    if "packages_on_slots" in truth:
        parts.append(f"{truth['packages_on_slots']} of {truth.get('packages', 0)} packages on "
                     "their slots")
    if "sensor_on_wall" in truth:
        parts.append("the sensor on the wall" if truth["sensor_on_wall"] is True
                     else "the sensor not on the wall")
    return ", ".join(parts) or "nothing known"


#: The behaviors whose work a platform's ground truth judges: placing packages on their slots,
#: pressing the sensor onto the wall.
_TRUTH_OF_BEHAVIOR: Mapping[str, tuple[str, ...]] = {
    "place": ("packages", "packages_on_slots"),
    "press": ("sensor_on_wall",),
}


def truth_for(behaviors: Iterable[str], truth: Mapping[str, Any]) -> dict[str, Any]:
    """The part of the ground truth that judges a mission running ``behaviors``: the
    packages only for a mission that places them, the sensor only for one that presses it
    (a hover in the shelf world has nothing to do with the packages on the table)."""
    keys = {k for b in behaviors for k in _TRUTH_OF_BEHAVIOR.get(b, ())}
    return {k: v for k, v in truth.items() if k in keys}

