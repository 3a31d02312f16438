"""Run clocks: which mission time each tick has, and when the runner may start it.

Owns the tick schedule of a run. Mission time is always ``k / rate_hz`` computed from the tick
count ``k``, never accumulated, so tick 150 000 at 50 Hz is exactly 3000.0 s and two runs of the
same mission see bit-identical times. :class:`SimulatedClock` (the default) lets ticks run as fast
as the machine allows; :class:`RealTimeClock` (``--realtime``) sleeps until each tick's wall time.
Both can be woken early (Ctrl-C), so a paced run stops at once.

Only the runner uses a clock; the interpreter never reads one. Imports only the standard library;
must not import the interpreter, adapters or CLI.
"""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["Clock", "RealTimeClock", "SimulatedClock", "make_clock"]


class Clock:
    """The tick schedule of a run: ``time_of(k)`` and ``wait_for(k)``."""

    realtime = False

    def __init__(self, rate_hz: float):
        if not rate_hz > 0:
            raise ValueError(f"the tick rate must be positive, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        # A plain flag, not a threading.Event: wake() runs in a signal handler, and Event.set
        # takes the lock that an Event.wait being interrupted may hold (a Ctrl-C deadlocked a
        # real-time run that way). A flag set and read between bytecodes needs no lock.
        self._woken = False

    def time_of(self, k: int) -> float:
        """Mission time of tick ``k`` in seconds. A division, not a sum: no drift."""
        return k / self.rate_hz

    def tick_at_or_after(self, t: float) -> int:
        """The first tick whose time is ``t`` or later (with a nanosecond of slack, so that
        ``2 s`` at 50 Hz is tick 100 even though 2.0 * 50 may round either way)."""
        k = max(0, int(t * self.rate_hz))
        while self.time_of(k) < t - 1e-9:
            k += 1
        while k > 0 and self.time_of(k - 1) >= t - 1e-9:
            k -= 1
        return k

    def start(self) -> None:
        """Called once, just before tick 0."""

    def wait_for(self, k: int) -> None:
        """Return when tick ``k`` may run."""

    def wake(self) -> None:
        """End any current or future wait (used on Ctrl-C) within WAKE_SLICE_S; safe from a
        signal handler: it only sets a flag."""
        self._woken = True

    def unwake(self) -> None:
        """Pace waits again after a wake() (the last resort after a Ctrl-C flies in real
        time, not as fast as the platform answers)."""
        self._woken = False


#: The longest a wake() waits for a sleeping real-time clock to notice it.
WAKE_SLICE_S = 0.01


class SimulatedClock(Clock):
    """Ticks as fast as possible: simulated time, the default of ``missionlang run``."""


class RealTimeClock(Clock):
    """Paces ticks to the wall clock: tick ``k`` starts ``k / rate_hz`` seconds after tick 0.

    A tick that starts more than one period late does not make the following ticks run back to
    back to catch up (that would hand the platform a burst of stale commands); the schedule is
    re-anchored at the late tick instead, as ROS ``Rate`` does. The runner logs the overrun.
    """

    realtime = True

    def __init__(self, rate_hz: float, *, monotonic: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        super().__init__(rate_hz)
        self._monotonic = monotonic
        self._sleep = sleep
        self._anchor_wall = 0.0
        self._anchor_k = 0
        self.reanchored = 0  # how often the schedule slipped (for tests and reports)

    def start(self) -> None:
        self._anchor_wall = self._monotonic()
        self._anchor_k = 0

    def wait_for(self, k: int) -> None:
        due = self._anchor_wall + (k - self._anchor_k) * self.period_s
        now = self._monotonic()
        if due > now:
            # In slices, so that a wake() from a signal handler ends the wait soon: a sleep
            # resumes after a handler returns (PEP 475) and would run its whole length.
            while not self._woken:
                remaining = due - self._monotonic()
                if remaining <= 0.0:
                    break
                self._sleep(min(remaining, WAKE_SLICE_S))
        elif now - due > self.period_s:
            self._anchor_wall, self._anchor_k = now, k
            self.reanchored += 1


def make_clock(rate_hz: float, *, realtime: bool) -> Clock:
    return RealTimeClock(rate_hz) if realtime else SimulatedClock(rate_hz)
