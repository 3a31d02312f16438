"""Judging a scenario's expectations on the run's record (see ``run.Record``): every entry
and exit in order, the configurations, dropped events, faults, commands, signal values."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from missionlang.adapters.base import truth_agrees, truth_text
from missionlang.scenario.model import Expectation, ScenarioResult, TimeRef

if TYPE_CHECKING:
    from missionlang.scenario.run import Record

_EPS = 1e-9


class _Unresolved(Exception):
    """A window's or a time's reference never happened: the expectation cannot hold."""


def judge(e: Expectation, i: int, record: Record, run: ScenarioResult,
          final_active: Sequence[str]) -> str | None:
    """None when ``e`` holds, else what happened instead."""
    try:
        lo, hi = _window(e, record)
        return _JUDGES[e.kind](e, i, record, run, final_active, lo, hi)
    except _Unresolved as exc:
        return str(exc)


def _time(ref: TimeRef, record: Record) -> float:
    t = record.resolve(ref)
    if t is None:
        assert ref.state is not None
        n = len((record.entries if ref.edge == "entered" else record.exits).get(ref.state,
                                                                                 []))
        seen = "never" if n == 0 else f"only {n} time{'s' * (n != 1)}"
        raise _Unresolved(f"the time {ref.describe()} never came: '{ref.state}' was "
                          f"{ref.edge} {seen}")
    return t


def _window(e: Expectation, record: Record) -> tuple[float, float]:
    if e.window is None:
        return -math.inf, math.inf
    return _time(e.window[0], record), _time(e.window[1], record)


def _inside(t: float, lo: float, hi: float) -> bool:
    return lo - _EPS <= t <= hi + _EPS


def _count_problem(e: Expectation, hits: Sequence[float], what: str) -> str | None:
    """For unhandled, fault, command: at least once, exactly ``count``, or ``never``."""
    shown = ", ".join(f"{x:g} s" for x in hits[:8])
    n = len(hits)
    if e.never or e.count == 0:
        return f"{what} {n} time{'s' * (n != 1)} (at {shown})" if hits else None
    if e.count is not None:
        if n == e.count:
            return None
        return f"{what} {n} time{'s' * (n != 1)}" + (f" (at {shown})" if hits else "")
    return None if hits else f"{what} 0 times"


def _entered(e: Expectation, i: int, record: Record, run: ScenarioResult,
             final_active: Sequence[str], lo: float, hi: float) -> str | None:
    times = record.entries.get(e.state or "", [])
    inside = [x for x in times if _inside(x, lo, hi)]
    if e.count is not None:
        if len(inside) == e.count:
            return None
        shown = ", ".join(f"{x:g} s" for x in inside[:8])
        return f"it was entered {len(inside)} time{'s' * (len(inside) != 1)}" + \
            (f" (at {shown})" if inside else "")
    if e.kind == "entered" and not inside:
        seen = ", ".join(f"{x:g} s" for x in times[:5])
        return f"it was entered at {seen}" if times else "it was never entered"
    if e.kind == "never" and inside:
        return f"it was entered at {inside[0]:g} s"
    return None


def _sequence(e: Expectation, i: int, record: Record, run: ScenarioResult,
              final_active: Sequence[str], lo: float, hi: float) -> str | None:
    names = [name for t, name in record.order if _inside(t, lo, hi)]
    k = 0
    for name in names:
        if k < len(e.states) and name == e.states[k]:
            k += 1
    if k == len(e.states):
        return None
    return (f"after {' → '.join(e.states[:k]) or 'the start'}, '{e.states[k]}' was "
            "never entered" + (f" (entered, in order: {', '.join(names[:12])})"
                               if names else ""))


def _active(e: Expectation, i: int, record: Record, run: ScenarioResult,
            final_active: Sequence[str], lo: float, hi: float) -> str | None:
    assert e.at is not None
    at = _time(e.at, record)
    now = frozenset[str]()
    for t, config in record.configs:
        if t > at + _EPS:
            break
        now = config
    if e.state in now:
        return None
    return f"at {at:g} s the active states were {', '.join(sorted(now)) or 'none'}"


def _running(e: Expectation, i: int, record: Record, run: ScenarioResult,
             final_active: Sequence[str], lo: float, hi: float) -> str | None:
    assert e.at is not None
    at = _time(e.at, record)
    done = record.finished_at is not None and record.finished_at <= at + _EPS
    if e.running and done:
        return f"it finished at {record.finished_at:g} s ({run.outcome}, state " \
            f"'{run.final_state}')"
    if not e.running and not done:
        if at > record.end_s + _EPS:
            return f"the run stopped at {record.end_s:g} s, before {at:g} s"
        return f"it was still running (in '{_config_at(record, at)}')"
    return None


def _config_at(record: Record, at: float) -> str:
    now = frozenset[str]()
    for t, config in record.configs:
        if t > at + _EPS:
            break
        now = config
    return max(now, key=len) if now else ""


def _final(e: Expectation, i: int, record: Record, run: ScenarioResult,
           final_active: Sequence[str], lo: float, hi: float) -> str | None:
    if run.outcome != e.final:
        return f"it ended in {run.outcome} (state '{run.final_state}', t = " \
            f"{run.sim_time_s:g} s)"
    if e.final == "success" and not truth_agrees(run.truth):
        # A success the world does not confirm is not one (a false success): the runner
        # never passes it, whether or not the scenario asks for the ground truth.
        return f"it reported success in '{run.final_state}', but the world's ground truth " \
            f"disagrees: {truth_text(run.truth)} (a false success)"
    return None


def _task(e: Expectation, i: int, record: Record, run: ScenarioResult,
          final_active: Sequence[str], lo: float, hi: float) -> str | None:
    if not run.truth:
        return "no ground truth judges this mission's task (the sim and the kinematic " \
            "double judge packages placed by 'place' and a sensor pressed by 'press')"
    done = truth_agrees(run.truth)
    if done != (e.task == "done"):
        return f"the world has {truth_text(run.truth)}"
    return None


def _final_state(e: Expectation, i: int, record: Record, run: ScenarioResult,
                 final_active: Sequence[str], lo: float, hi: float) -> str | None:
    if e.state in final_active:  # the innermost state, or a composite holding it
        return None
    return f"it ended in state '{run.final_state}' ({run.outcome})"


def _unhandled(e: Expectation, i: int, record: Record, run: ScenarioResult,
               final_active: Sequence[str], lo: float, hi: float) -> str | None:
    hits = [t for t, event in record.unhandled
            if (e.event is None or event == e.event) and _inside(t, lo, hi)]
    what = f"'{e.event}' was dropped" if e.event else "events were dropped"
    problem = _count_problem(e, hits, what)
    if problem and e.event is None and hits:
        names = sorted({ev for t, ev in record.unhandled if _inside(t, lo, hi)})
        problem += f": {', '.join(names)}"
    return problem


def _fault(e: Expectation, i: int, record: Record, run: ScenarioResult,
           final_active: Sequence[str], lo: float, hi: float) -> str | None:
    hits = [f for f in record.faults
            if (e.where is None or f.where == e.where)
            and (e.state is None or f.state == e.state
                 or f.state.startswith(e.state + "."))
            and (e.matching is None or e.matching in f.message) and _inside(f.t, lo, hi)]
    problem = _count_problem(e, [f.t for f in hits], "it was reported")
    if problem and hits:
        problem += f"; the first: '{hits[0].message}' in '{hits[0].state}'"
    elif problem and record.faults:
        problem += f" (other faults: {record.faults[0].where} in " \
            f"'{record.faults[0].state}': {record.faults[0].message})"
    return problem


def _command(e: Expectation, i: int, record: Record, run: ScenarioResult,
             final_active: Sequence[str], lo: float, hi: float) -> str | None:
    sent = record.commands.get(e.command or "", [])
    hits = [t for t, value in sent
            if _inside(t, lo, hi) and (not e.has_value or _same(value, e.value))]
    problem = _count_problem(e, hits, "it was sent")
    if problem and not hits and e.has_value:
        values = [v for t, v in sent if _inside(t, lo, hi)]
        if values:
            problem += f" (sent with {', '.join(sorted({repr(_plain(v)) for v in values})[:4])})"
    return problem


def _plain(value: Any) -> Any:
    return value.tolist() if hasattr(value, "tolist") else value


def _same(sent: Any, wanted: Any) -> bool:
    """A command's value against the expected one: numbers to 1e-9, lists elementwise,
    mappings key by key, anything else by equality."""
    sent = _plain(sent)
    if isinstance(wanted, bool) or isinstance(sent, bool):
        return sent is wanted or sent == wanted and type(sent) is type(wanted)
    if isinstance(wanted, (int, float)) and isinstance(sent, (int, float)):
        return abs(float(sent) - float(wanted)) <= 1e-9 * max(1.0, abs(float(wanted)))
    if isinstance(wanted, (list, tuple)) and isinstance(sent, (list, tuple)):
        return len(wanted) == len(sent) and all(
            _same(a, b) for a, b in zip(sent, wanted, strict=True))
    if isinstance(wanted, dict) and isinstance(sent, dict):
        return wanted.keys() == sent.keys() and all(_same(sent[k], wanted[k]) for k in wanted)
    return bool(sent == wanted)


def _signal(e: Expectation, i: int, record: Record, run: ScenarioResult,
            final_active: Sequence[str], lo: float, hi: float) -> str | None:
    values = [v for t, v in record.samples.get(i, []) if _inside(t, lo, hi)]
    if not values:
        return "the signal was never observed" + ("" if e.window is None else
                                                  " in the window")
    low, high = min(values), max(values)
    if e.minimum is not None and low < e.minimum:
        return f"it went down to {low:g}"
    if e.maximum is not None and high > e.maximum:
        return f"it went up to {high:g}"
    return None


_JUDGES = {
    "entered": _entered, "never": _entered, "sequence": _sequence, "active": _active,
    "running": _running, "final": _final, "final_state": _final_state, "task": _task,
    "unhandled": _unhandled, "fault": _fault, "command": _command, "signal": _signal,
}
