"""The runner: the impure loop around the pure interpreter (clock, adapter, events, run log).

Owns one run of a compiled mission on an adapter. Per tick ``k`` at mission time ``k / rate``:
wait for the clock; ``observe`` the adapter; run the estimators (a hook: none ship yet);
collect the events due (events script, stdin, the platform); ``Interpreter.tick``; hand the
commands the adapter understands to ``command``; write the run log; measure the tick's wall
time (here, never in the interpreter) and log an overrun when it exceeds the period. The run
ends when the mission reaches a final state, at the time limit, on Ctrl-C (the behavior is
stopped, the log closed, the summary written) or when the adapter itself fails. A plugin's
fault never ends a run: the interpreter turns it into ``error`` and the log keeps the traceback.

Also owns the inputs of a run that are not the mission: the events script
(:func:`load_events`) and the stdin reader of ``--interactive`` (:class:`InteractiveEvents`).

Imports the IR, interpreter, registries, adapters, clock and run log; must not import the CLI.
"""

from __future__ import annotations

import hashlib
import math
import queue
import signal
import threading
import time
import traceback
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from enum import Enum
from importlib import metadata
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, Protocol, TextIO

from missionlang import __version__, ir
from missionlang.adapters import adapters
from missionlang.adapters.base import Adapter, AdapterError, CommandRejected
from missionlang.adapters.last_resort import under_nobodys_control
from missionlang.behavior import Behavior
from missionlang.clock import Clock, make_clock
from missionlang.diagnostics import Diagnostic, Severity, suggestion_hint
from missionlang.estimation.health import HealthMonitor
from missionlang.interpreter import Fault, Interpreter, TickResult, TransitionRecord
from missionlang.registry import Registry, behaviors
from missionlang.runlog import LOG_FORMAT, RunLogWriter

__all__ = [
    "DEFAULT_TELEMETRY_HZ",
    "EXIT_INTERRUPTED",
    "Estimator",
    "EventSource",
    "InteractiveEvents",
    "RunOutcome",
    "RunSummary",
    "ScheduledEvent",
    "load_events",
    "run_mission",
]

DEFAULT_TELEMETRY_HZ = 10.0
#: On the wall clock (--realtime), a tick this many periods long is a fault of the running
#: behavior (S26): its state gets 'error', which the mission's policy handles.
OVERRUN_FAULT_TICKS = 3
#: The longest the last resort may take (mission time) to land a vehicle left flying.
LAST_RESORT_MAX_S = 180.0
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C
_EVENT_SLACK_S = 1e-9  # an event at 12 s is due at the tick whose time rounds to 12 s


class RunOutcome(str, Enum):
    """How a run ended. "failure" (the mission said so) and "timeout" (the time limit cut it
    short) stay apart, though both exit 1."""

    SUCCESS = "success"
    FAILURE = "failure"
    TIMEOUT = "timeout"
    INTERRUPTED = "interrupted"

    @property
    def exit_code(self) -> int:
        if self is RunOutcome.SUCCESS:
            return 0
        if self is RunOutcome.INTERRUPTED:
            return EXIT_INTERRUPTED
        return 1


@dataclass(frozen=True)
class ScheduledEvent:
    """One line of an events script: deliver ``event`` at mission time ``at_s``."""

    at_s: float
    event: str
    origin: ir.Origin | None = None


@dataclass
class RunSummary:
    """What ``--summary-json`` writes, and the ``end`` record of the run log."""

    outcome: RunOutcome
    final_state: str
    sim_time_s: float
    wall_time_s: float
    ticks: int
    transitions: list[dict[str, Any]] = field(default_factory=list)
    unhandled_events: list[dict[str, Any]] = field(default_factory=list)
    faults: list[dict[str, Any]] = field(default_factory=list)
    reason: str = ""
    overruns: int = 0
    max_tick_wall_s: float = 0.0
    #: What ended the run: "final_state", "time_limit", "interrupted", "adapter_failure", or
    #: "last_resort" when the vehicle was still flying then and the last resort took it (S24).
    ended_by: str = "final_state"
    #: The last resort's record when it ran: why the run ended before it ("cause"), when it
    #: started and ended, the ticks it ran, and how ("result": landed, pilot, timed_out,
    #: unavailable, interrupted, adapter_failed).
    last_resort: dict[str, Any] | None = None

    @property
    def exit_code(self) -> int:
        return self.outcome.exit_code

    def to_json(self) -> dict[str, Any]:
        return {
            "outcome": self.outcome.value,
            "final_state": self.final_state,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "ticks": self.ticks,
            "transitions": self.transitions,
            "unhandled_events": self.unhandled_events,
            "faults": self.faults,
            "reason": self.reason,
            "overruns": self.overruns,
            "max_tick_wall_s": self.max_tick_wall_s,
            "ended_by": self.ended_by,
            "last_resort": self.last_resort,
        }


class EventSource(Protocol):
    """Live events (``--interactive``): whatever arrived since the last poll."""

    def poll(self, t: float) -> Sequence[str]: ...


class Estimator(Protocol):
    """The estimator hook (thrust gain, contact force; a later issue ships them): given the
    tick's signals, return the values of the signals it publishes."""

    def update(self, t: float, signals: Mapping[str, Any]) -> Mapping[str, Any]: ...


# ---------------------------------------------------------------------- events script

def load_events(path: str | Path, declared: Collection[str], *, display: str | None = None
                ) -> tuple[list[ScheduledEvent], list[Diagnostic]]:
    """Read an events script: a YAML list of ``{at: DURATION, event: NAME}``.

    Returns the events in time order (stable for equal times) and the diagnostics: errors
    (file:line:column, like a mission's) and a warning for each event the mission does not
    declare; such an event is still delivered, and the interpreter logs it as unhandled.
    """
    from missionlang.loader import load_file
    from missionlang.units import Dim, UnitError, convert

    name = display or str(path)
    loaded = load_file(Path(path), name)
    if not loaded.ok:
        return [], loaded.diagnostics
    source = loaded.source
    data = loaded.data
    problems: list[Diagnostic] = []
    form = "an events script is a list of {at: DURATION, event: NAME}, e.g. '- {at: 12 s, " \
           "event: go}'"
    if not isinstance(data, list):
        return [], [source.diagnostic((), "ML203", "expected a list of events", hint=form)]
    out: list[ScheduledEvent] = []
    for i, item in enumerate(data):
        if not isinstance(item, dict):
            problems.append(source.diagnostic((i,), "ML203", "expected {at: DURATION, event: "
                                              "NAME}", hint=form))
            continue
        ok = True
        for key in item:
            if key not in ("at", "event"):
                problems.append(source.diagnostic(
                    (i, key), "ML201", f"unknown key '{key}' in an events-script entry",
                    hint=suggestion_hint(str(key), ("at", "event"), "keys"), key=True))
                ok = False
        for key in ("at", "event"):
            if key not in item:
                problems.append(source.diagnostic((i,), "ML202", f"missing '{key}'", hint=form))
                ok = False
        if not ok:
            continue
        try:
            at_s = convert(item["at"], Dim(s=1))
        except UnitError as exc:
            problems.append(source.diagnostic((i, "at"), "ML306", f"'at': {exc.message}",
                                              hint=exc.hint or "write a duration like '12 s'"))
            continue
        if at_s < 0:
            problems.append(source.diagnostic((i, "at"), "ML313",
                                              "'at' must not be negative"))
            continue
        event = item["event"]
        if not isinstance(event, str) or not event.isidentifier():
            problems.append(source.diagnostic((i, "event"), "ML203",
                                              f"an event name is a word, got {event!r}"))
            continue
        m = source.mark((i, "event"))
        if event not in declared:
            problems.append(replace(source.diagnostic(
                (i, "event"), "ML304", f"event '{event}' is not declared by the mission; it "
                "will be delivered and logged as unhandled",
                hint=suggestion_hint(event, declared, "events")), severity=Severity.WARNING))
        out.append(ScheduledEvent(at_s, event, ir.Origin(name, m.line, m.column)))
    out.sort(key=lambda e: e.at_s)
    return out, problems


# ---------------------------------------------------------------------- stdin events
class InteractiveEvents:
    """Reads event names from a text stream (stdin) in a thread and hands them to the loop.

    One or more names per line, separated by spaces; ``#`` starts a comment. A word that is
    not a name is refused with a warning; a name the mission does not declare is warned about
    and delivered (the interpreter logs it as unhandled), as in an events script.
    """

    def __init__(self, stream: TextIO, *, declared: Collection[str] = (),
                 warn: Callable[[str], None] | None = None):
        self._stream = stream
        self._declared = frozenset(declared)
        self._warn = warn or (lambda message: None)
        self._queue: queue.SimpleQueue[str] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self.eof = threading.Event()

    def start(self) -> InteractiveEvents:
        if self._thread is None:
            # A daemon thread: a blocked read of stdin must not keep the process alive.
            self._thread = threading.Thread(target=self._read, name="missionlang-stdin",
                                            daemon=True)
            self._thread.start()
        return self

    def pending(self) -> int:
        return self._queue.qsize()

    def poll(self, t: float) -> list[str]:
        out: list[str] = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out

    def _read(self) -> None:
        try:
            for line in self._stream:
                for word in line.split("#", 1)[0].split():
                    if not word.isidentifier():
                        self._warn(f"'{word}' is not an event name; ignored")
                        continue
                    if self._declared and word not in self._declared:
                        self._warn(f"event '{word}' is not declared by the mission; delivered "
                                   "and logged as unhandled ("
                                   + suggestion_hint(word, self._declared, "events") + ")")
                    self._queue.put(word)
        except (OSError, ValueError):  # stdin closed under us: no more live events
            pass
        finally:
            self.eof.set()


# ---------------------------------------------------------------------- the loop
class _AdapterFailed(Exception):
    def __init__(self, where: str, exc: BaseException):
        super().__init__(f"{where}: {type(exc).__name__}: {exc}")
        self.where = where
        self.exc = exc


class _SigintGuard:
    """The first Ctrl-C asks the loop to stop after the current tick (and wakes a sleeping
    clock); a second one raises KeyboardInterrupt at once, for a behavior that hangs."""

    def __init__(self, clock: Clock):
        self.clock = clock
        self.requested = False
        self._old: Any = None
        self._installed = False

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self.clock.wake()

    def __enter__(self) -> _SigintGuard:
        if threading.current_thread() is threading.main_thread():
            old = signal.getsignal(signal.SIGINT)
            if old is not signal.SIG_IGN:  # started with SIGINT ignored (nohup): keep it so
                self._old = signal.signal(signal.SIGINT, self._handle)
                self._installed = True
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._old)


class _Recorder:
    """Writes the log records of a run and keeps what the summary needs."""

    def __init__(self, log: RunLogWriter | None):
        self.log = log
        self.transitions: list[dict[str, Any]] = []
        self.unhandled: list[dict[str, Any]] = []
        self.faults: list[dict[str, Any]] = []
        self.overruns = 0
        self.max_tick_wall_s = 0.0
        self._obs: dict[str, Any] = {}

    def write(self, record: dict[str, Any]) -> None:
        if self.log is not None:
            self.log.write(record)

    def obs(self, t: float, signals: Mapping[str, Any]) -> None:
        if self.log is None:
            return
        prev = self._obs
        changed = {k: v for k, v in signals.items() if k not in prev or not _same(prev[k], v)}
        record: dict[str, Any] = {"type": "obs", "t": t, "signals": changed}
        gone = [k for k in prev if k not in signals]
        if gone:  # signals the adapter stopped publishing: the replay must drop them too
            record["removed"] = gone
            for k in gone:
                del prev[k]
        prev.update(changed)
        self.write(record)

    def event(self, t: float, event: str, source: str) -> None:
        self.write({"type": "event", "t": t, "event": event, "source": source})

    def result(self, t: float, r: TickResult) -> None:
        # Outcomes first: within a tick an outcome comes before the transition it enables.
        for state, outcome in r.outcomes:
            self.write({"type": "outcome", "t": t, "state": state, "outcome": outcome})
        for tr in r.transitions:
            self.transition(tr)
        for event in r.unhandled_events:
            self.unhandled.append({"t": t, "event": event})
            self.write({"type": "unhandled_event", "t": t, "event": event})
        for f in r.faults:
            self.fault(f)
        for state, text in r.logs:
            self.write({"type": "log", "t": t, "state": state, "text": text})

    def transition(self, tr: TransitionRecord) -> None:
        self.transitions.append({"t": tr.t, "from": tr.source, "to": tr.target,
                                 "trigger": tr.trigger, "recovery": tr.recovery,
                                 "transition": tr.transition})
        self.write({"type": "transition", "t": tr.t, "from": tr.source, "to": tr.target,
                    "trigger": tr.trigger, "transition": tr.transition, "event": tr.event,
                    "outcome": tr.outcome, "recovery": tr.recovery,
                    "retry_exhausted": tr.retry_exhausted})

    def fault(self, f: Fault) -> None:
        self.faults.append({"t": f.t, "state": f.state, "where": f.where,
                            "message": f.message})
        self.write({"type": "fault", "t": f.t, "state": f.state, "where": f.where,
                    "message": f.message, "detail": f.detail})

    def overrun(self, t: float, tick_wall_s: float, period_s: float) -> None:
        self.overruns += 1
        self.write({"type": "overrun", "t": t, "tick_wall_s": tick_wall_s,
                    "period_s": period_s})


def _same(a: Any, b: Any) -> bool:
    return a is b or (type(a) is type(b) and a == b)


def run_mission(
    mission: ir.Mission,
    adapter: Adapter,
    *,
    seed: int = 0,
    until_s: float | None = None,
    events_script: Sequence[ScheduledEvent] | None = None,
    log_path: str | Path | None = None,
    realtime: bool = False,
    telemetry_hz: float = DEFAULT_TELEMETRY_HZ,
    interactive_source: EventSource | None = None,
    status: Callable[[float, str], None] | None = None,
    on_tick: Callable[[float, str, Mapping[str, Any]], None] | None = None,
    estimators: Sequence[Estimator] = (),
    registry: Registry[type[Behavior]] | None = None,
    clock: Clock | None = None,
) -> RunSummary:
    """Run ``mission`` on ``adapter`` until it ends; the adapter is closed afterwards.

    ``until_s`` bounds the mission time (the run then ends with outcome ``timeout``);
    ``events_script`` and ``interactive_source`` deliver external events; ``log_path`` writes a
    run log; ``telemetry_hz`` (0: none) is the rate of its telemetry records; ``status`` is
    called after every tick with the time and the innermost active state; ``on_tick`` likewise,
    with the interpreter's signal table of the tick as well (observations, estimates, the
    behaviors' published signals and the variables: the ``--video`` and ``--plot`` recorders,
    the campaign's metrics).
    """
    clock = clock or make_clock(mission.rate_hz, realtime=realtime)
    reg = registry or behaviors()
    interp = Interpreter(mission, registry=reg)
    health = HealthMonitor()
    try:
        log = RunLogWriter(log_path) if log_path is not None else None
    except OSError:
        _close(adapter, 0.0, _Recorder(None), "")
        raise
    rec = _Recorder(log)
    script = sorted(events_script or (), key=lambda e: e.at_s)
    next_event = 0
    capabilities: frozenset[str] = frozenset()
    refused: set[str] = set()
    period_s = clock.period_s
    tele_next = 0  # index of the next telemetry slot (slot i is at i / telemetry_hz)
    last_k = clock.tick_at_or_after(until_s) if until_s is not None else None
    started = False
    ticks = 0
    t = attempt_t = 0.0
    leaf = ""
    outcome: RunOutcome | None = None
    reason = ""
    ended_by = "interrupted"
    last_signals: Mapping[str, Any] = {}
    last_resort: dict[str, Any] | None = None
    adapter_ok = True
    wall_start = time.perf_counter()
    try:
        capabilities = adapter.capabilities()
        rec.write(_header(mission, adapter, reg, seed=seed, until_s=until_s, realtime=realtime,
                          telemetry_hz=telemetry_hz))
        with _SigintGuard(clock) as guard:
            try:
                clock.start()
                k = 0
                while True:
                    if last_k is not None and k > last_k:
                        outcome = RunOutcome.TIMEOUT
                        reason = f"the time limit of {until_s:g} s was reached in '{leaf}'"
                        ended_by = "time_limit"
                        break
                    clock.wait_for(k)
                    if guard.requested:
                        break
                    t_k = attempt_t = clock.time_of(k)
                    tick_start = time.perf_counter()
                    observation = _observe(adapter, t_k)
                    t = t_k
                    last_signals = observation
                    rec.obs(t, observation)
                    signals = _estimate(t, observation, estimators, rec, leaf, health)
                    # External events, in a fixed order: script, stdin, platform.
                    due: list[tuple[str, str]] = []
                    while next_event < len(script) and \
                            script[next_event].at_s <= t + _EVENT_SLACK_S:
                        due.append((script[next_event].event, "script"))
                        next_event += 1
                    if interactive_source is not None:
                        due.extend((e, "interactive") for e in interactive_source.poll(t))
                    due.extend((e, "adapter") for e in _poll_adapter(adapter, t))
                    for event, source in due:
                        rec.event(t, event, source)
                    if not started:
                        result = interp.start(t, signals, [e for e, _ in due])
                        started = True
                    else:
                        result = interp.tick(t, signals, [e for e, _ in due])
                    rec.result(t, result)
                    leaf = result.leaf
                    commands = _accepted(result, capabilities, refused, adapter.name, rec, t)
                    _command(adapter, t, commands, rec, leaf)
                    if telemetry_hz > 0 and t * telemetry_hz + 1e-9 >= tele_next:
                        rec.write({"type": "telemetry", "t": t, "state": leaf,
                                   "signals": dict(signals), "commands": dict(commands)})
                        tele_next = math.floor(t * telemetry_hz + 1e-9) + 1
                    ticks += 1
                    tick_wall_s = time.perf_counter() - tick_start
                    rec.max_tick_wall_s = max(rec.max_tick_wall_s, tick_wall_s)
                    if tick_wall_s > period_s:
                        rec.overrun(t, tick_wall_s, period_s)
                        if clock.realtime and tick_wall_s > OVERRUN_FAULT_TICKS * period_s:
                            _overran(interp, t, tick_wall_s, period_s, rec)
                    if status is not None:
                        status(t, leaf)
                    if on_tick is not None:  # with what behaviors published this tick
                        on_tick(t, leaf, interp.signal_table)
                    if result.finished is not None:
                        outcome = RunOutcome(result.finished.value)
                        reason = f"reached the final state '{leaf}' ({result.finished.value})"
                        ended_by = "final_state"
                        break
                    if guard.requested:
                        break
                    k += 1
            except KeyboardInterrupt:
                pass
            except _AdapterFailed as exc:
                outcome = RunOutcome.FAILURE
                reason = f"adapter '{adapter.name}' failed in {exc}"
                ended_by, adapter_ok = "adapter_failure", False
                detail = "" if isinstance(exc.exc, AdapterError) else "".join(
                    traceback.format_exception(exc.exc))
                rec.fault(Fault(attempt_t, leaf, exc.where, str(exc), detail))
            if outcome is None:
                outcome = RunOutcome.INTERRUPTED
                reason = "interrupted (Ctrl-C)"
            _shutdown(interp, started, t, rec)
            started = False
            if adapter_ok and adapter.flies and under_nobodys_control(last_signals):
                last_resort, t = _land(adapter, clock, clock.tick_at_or_after(t) + 1, rec,
                                       last_signals, telemetry_hz, ended_by, status, on_tick)
                ticks += int(last_resort["ticks"])
                ended_by = "last_resort"
                reason, outcome = _after_last_resort(reason, outcome, last_resort)
    except KeyboardInterrupt:  # outside the loop (a second Ctrl-C while shutting down)
        outcome, reason = RunOutcome.INTERRUPTED, "interrupted (Ctrl-C)"
    except BaseException as exc:  # a bug, or the caller's status/event source raised
        outcome = RunOutcome.FAILURE
        reason = f"the run stopped on an error: {type(exc).__name__}: {exc}"
        raise
    finally:
        if started:
            _shutdown(interp, started, t, rec)
        _close(adapter, t, rec, leaf)
        summary = RunSummary(
            outcome=outcome or RunOutcome.INTERRUPTED,
            final_state=interp.leaf or leaf,
            sim_time_s=t,
            wall_time_s=time.perf_counter() - wall_start,
            ticks=ticks,
            transitions=rec.transitions,
            unhandled_events=rec.unhandled,
            faults=rec.faults,
            reason=reason or "interrupted",
            overruns=rec.overruns,
            max_tick_wall_s=rec.max_tick_wall_s,
            ended_by=ended_by,
            last_resort=last_resort,
        )
        if log is not None:
            try:
                rec.write({"type": "end", **summary.to_json()})
            finally:
                log.close()
    return summary


def _overran(interp: Interpreter, t: float, tick_wall_s: float, period_s: float,
             rec: _Recorder) -> None:
    """S26: a tick that took OVERRUN_FAULT_TICKS periods or more of wall time, in real time, is
    the running behavior's fault: reported, and its state ends with 'error' at its next step
    (handled as its own error would be), so the mission's policy deals with a plugin that
    stalls the loop."""
    state = interp.behavior_state
    if state is None or interp.finished is not None:
        return
    rec.fault(Fault(t, state, "overrun", f"the tick took {tick_wall_s * 1e3:.0f} ms, more than "
                    f"{OVERRUN_FAULT_TICKS} periods ({OVERRUN_FAULT_TICKS * period_s * 1e3:.0f} "
                    "ms) of the real-time loop: the behavior is stopped with 'error'"))
    interp.force_outcome(state, "error")


def _land(adapter: Adapter, clock: Clock, k: int, rec: _Recorder, signals: Mapping[str, Any],
          telemetry_hz: float, cause: str, status: Callable[[float, str], None] | None,
          on_tick: Callable[[float, str, Mapping[str, Any]], None] | None
          ) -> tuple[dict[str, Any], float]:
    """The last resort (S24): the mission is over (its behavior stopped) and the vehicle is
    still flying under nobody's control. Tick the adapter's last resort from tick ``k`` until
    the vehicle is down and disarmed, the pilot has it, or LAST_RESORT_MAX_S pass. Returns the
    record for the summary (with the ticks it ran) and the time it ended."""
    t = clock.time_of(k)
    plan = adapter.last_resort()
    record: dict[str, Any] = {"cause": cause, "started_s": t, "ended_s": t, "ticks": 0,
                              "description": plan.description if plan else None}
    rec.write({"type": "last_resort", "t": t, "phase": "begin", "cause": cause,
               "description": record["description"]})
    if plan is None:
        record["result"] = "unavailable"
        rec.write({"type": "last_resort", "t": t, "phase": "end", "result": "unavailable"})
        return record, t
    clock.unwake()  # after a Ctrl-C: land at the platform's pace, not as fast as it answers
    result = "timed_out"
    tele_next = 0
    try:
        plan.begin(t, signals)
        deadline = t + LAST_RESORT_MAX_S
        while True:
            clock.wait_for(k)
            t = clock.time_of(k)
            observation = _observe(adapter, t)
            rec.obs(t, observation)
            if not under_nobodys_control(observation):
                result = "landed" if observation.get("autopilot.armed") is not True else "pilot"
                break
            if t > deadline:
                break
            step = plan.step(t, observation)
            _command(adapter, t, step.commands, rec, "last_resort")
            record["ticks"] += 1
            if telemetry_hz > 0 and t * telemetry_hz + 1e-9 >= tele_next:
                rec.write({"type": "telemetry", "t": t, "state": "last_resort",
                           "signals": dict(observation), "commands": dict(step.commands)})
                tele_next = math.floor(t * telemetry_hz + 1e-9) + 1
            if status is not None:
                status(t, "last_resort")
            if on_tick is not None:  # the plot and video show the landing too
                on_tick(t, "last_resort", observation)
            k += 1
    except KeyboardInterrupt:  # a second Ctrl-C: the operator stops the landing too
        result = "interrupted"
    except _AdapterFailed as exc:
        result = "adapter_failed"
        rec.fault(Fault(t, "last_resort", exc.where, str(exc), "" if isinstance(
            exc.exc, AdapterError) else "".join(traceback.format_exception(exc.exc))))
    record["ended_s"], record["result"] = t, result
    rec.write({"type": "last_resort", "t": t, "phase": "end", "result": result})
    return record, t


_LAST_RESORT_RESULTS = {
    "landed": "the last resort landed it and disarmed the motors",
    "pilot": "the pilot took it over during the last resort",
    "timed_out": "the last resort did not get it down in time; it may still be flying",
    "unavailable": "the adapter has no last resort; it is still flying",
    "interrupted": "the last resort was interrupted; it may still be flying",
    "adapter_failed": "the adapter failed during the last resort; it may still be flying",
}


def _after_last_resort(reason: str, outcome: RunOutcome | None, record: Mapping[str, Any]
                       ) -> tuple[str, RunOutcome]:
    """The summary's reason and outcome once the last resort has run: a vehicle it did not
    get down (or hand to the pilot) never ends a run that says success."""
    result = str(record["result"])
    text = (f"{reason}; the vehicle was still flying: {_LAST_RESORT_RESULTS[result]} "
            f"({record['ended_s']:.2f} s)")
    final = outcome or RunOutcome.INTERRUPTED
    if result not in ("landed", "pilot") and final is RunOutcome.SUCCESS:
        final = RunOutcome.FAILURE
    return text, final


def _observe(adapter: Adapter, t: float) -> Mapping[str, Any]:
    try:
        observation = adapter.observe(t)
    except Exception as exc:
        raise _AdapterFailed("observe()", exc) from exc
    if not isinstance(observation, Mapping):
        raise _AdapterFailed("observe()", TypeError(
            f"returned {type(observation).__name__}, not a mapping of signal values"))
    return observation


def _poll_adapter(adapter: Adapter, t: float) -> Sequence[str]:
    try:
        return [str(e) for e in adapter.poll_events(t)]
    except Exception as exc:
        raise _AdapterFailed("poll_events()", exc) from exc


def _estimate(t: float, observation: Mapping[str, Any], estimators: Sequence[Estimator],
              rec: _Recorder, state: str, health: HealthMonitor) -> Mapping[str, Any]:
    """The estimator stage of the loop: observation in, signal table out. The health monitor
    first (S25: an unhealthy sensor's signals hold their last good values, and
    ``<sensor>.healthy`` says so), then the estimator hooks."""
    table = dict(observation)
    table.update(health.update(t, table))
    for change in health.changes:
        rec.write({"type": "health", "t": change.t, "sensor": change.sensor,
                   "healthy": change.healthy, "reason": change.reason})
    if not estimators:
        return table
    for estimator in estimators:
        try:
            table.update(estimator.update(t, table))
        except Exception as exc:  # a broken estimator leaves its signals stale, not the run
            rec.fault(Fault(t, state, "estimator", f"{type(estimator).__name__}.update() "
                            f"raised {type(exc).__name__}: {exc}", traceback.format_exc()))
    return table


def _accepted(result: TickResult, capabilities: frozenset[str], refused: set[str],
              adapter_name: str, rec: _Recorder, t: float) -> Mapping[str, Any]:
    """The commands the adapter understands; each unknown name is a fault (once per run)."""
    commands = result.commands
    if not commands or all(key in capabilities for key in commands):
        return commands
    kept: dict[str, Any] = {}
    for key, value in commands.items():
        if key in capabilities:
            kept[key] = value
        elif key not in refused:
            refused.add(key)
            rec.fault(Fault(t, result.leaf, "command", f"adapter '{adapter_name}' has no "
                            f"command '{key}'; it is dropped ("
                            + suggestion_hint(key, capabilities, "commands") + ")"))
    return kept


def _command(adapter: Adapter, t: float, commands: Mapping[str, Any], rec: _Recorder,
             state: str) -> None:
    try:
        adapter.command(t, commands)
    except CommandRejected as exc:  # malformed commands: reported, the rest applied
        for problem in exc.problems:
            rec.fault(Fault(t, state, "command", f"adapter '{adapter.name}' rejected a "
                            f"command: {problem}"))
    except Exception as exc:
        raise _AdapterFailed("command()", exc) from exc


def _shutdown(interp: Interpreter, started: bool, t: float, rec: _Recorder) -> None:
    if not started:
        return
    try:
        result = interp.stop(t)
    except Exception as exc:  # e.g. Ctrl-C landed mid-tick; the log says so
        rec.fault(Fault(t, interp.leaf, "shutdown", f"the interpreter did not stop cleanly: "
                        f"{type(exc).__name__}: {exc}", traceback.format_exc()))
        return
    rec.result(t, result)


def _close(adapter: Adapter, t: float, rec: _Recorder, state: str) -> None:
    try:
        adapter.close()
    except Exception as exc:
        rec.fault(Fault(t, state, "adapter.close", f"adapter '{adapter.name}' raised in "
                        f"close(): {type(exc).__name__}: {exc}", traceback.format_exc()))


# ---------------------------------------------------------------------- provenance
def _sha256(path: str | Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _plugin(name: str, entry_package: str | None, obj: object) -> dict[str, Any]:
    module = obj.__module__ if isinstance(obj, type) else type(obj).__module__
    package = entry_package or module.split(".")[0]
    try:
        version: str | None = metadata.version(package)
    except (metadata.PackageNotFoundError, ValueError):
        version = None
    return {"name": name, "package": package, "version": version}


def plugins_used(mission: ir.Mission, adapter: Adapter,
                 registry: Registry[type[Behavior]] | None = None) -> list[dict[str, Any]]:
    """``{name, kind, package, version}`` of every behavior the mission uses, and the
    adapter."""
    reg = registry or behaviors()
    out = []
    for name in sorted({s.behavior for s in mission.states.values() if s.behavior}):
        entry = reg.entry(name)
        try:
            cls: object = reg.get(name)
        except Exception:  # reported by the interpreter as a fault when the state is entered
            cls = object
        out.append({**_plugin(name, entry.package if entry else None, cls),
                    "kind": "behavior"})
    entry = adapters().entry(adapter.name)
    out.append({**_plugin(adapter.name, entry.package if entry else None, type(adapter)),
                "kind": "adapter"})
    return out


def _header(mission: ir.Mission, adapter: Adapter, registry: Registry[type[Behavior]], *,
            seed: int, until_s: float | None, realtime: bool, telemetry_hz: float
            ) -> dict[str, Any]:
    return {
        "type": "header",
        "log_format": LOG_FORMAT,
        "missionlang": __version__,
        "mission": mission.file,
        "mission_name": mission.name,
        "mission_sha256": _sha256(mission.file),
        "files": [{"path": f, "sha256": _sha256(f)} for f in mission.files],
        "plugins": plugins_used(mission, adapter, registry),
        "params": {name: p.value for name, p in mission.params.items()},
        "seed": seed,
        "adapter": adapter.name,
        "rate_hz": mission.rate_hz,
        "until_s": until_s,
        "realtime": realtime,
        "telemetry_hz": telemetry_hz,
        "signals": [{"name": s.name, "type": s.type.value, "unit": s.unit, "doc": s.doc,
                     "source": s.source} for s in adapter.signals().values()],
        "capabilities": sorted(adapter.capabilities()),
        "started_wall": datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
    }
