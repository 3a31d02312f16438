"""``replay``: plays back the observations recorded in a run log.

The log to play is the adapter's ``world`` (``missionlang run MISSION --adapter replay --world
RUN.jsonl``). ``observe(t)`` returns the full signal table the original adapter published at
tick ``t`` (rebuilt from the change-only ``obs`` records); a time the log does not hold is an
error. ``poll_events(t)`` re-delivers the external events the original run received at ``t``
(from its events script, stdin or its platform), so the same mission replayed needs no other
input to give the identical transition trace. ``command`` records nothing; the capabilities and
the signal catalogue are the recorded adapter's, so commands are checked as they were.

A changed mission can be replayed on old data too: that is how a fix is tried on a recorded run.

Imports the adapter interface, the run-log reader and signals; must not import the runner or
CLI.
"""

from __future__ import annotations

import bisect
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from missionlang.adapters.base import Adapter, AdapterError
from missionlang.runlog import LOG_FORMAT, RunLogError, read_log
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue, SignalSpec, SignalType

__all__ = ["ReplayAdapter"]

_SLACK_S = 1e-9  # times are k / rate_hz on both sides; the slack only forgives a re-rounding


class ReplayAdapter(Adapter):
    name = "replay"
    summary = "Play back the observations and events recorded in a run log (--world RUN.jsonl)."
    flies = False  # a recording: the run's own last resort is in the log it plays back

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = ()) -> None:
        super().__init__(seed=seed, world=world, rate_hz=rate_hz, events=events)
        if self.world is None:
            raise AdapterError("the replay adapter plays back a run log, and none was given",
                               hint="pass the log of an earlier run: --world RUN.jsonl")
        try:
            data = read_log(self.world)
        except RunLogError as exc:
            raise AdapterError(f"replay: {exc}") from None
        header = data.header
        if header.get("log_format") != LOG_FORMAT:
            raise AdapterError(f"replay: {self.world} has run-log format "
                               f"{header.get('log_format')!r}; this missionlang reads format "
                               f"{LOG_FORMAT}")
        recorded_rate = header.get("rate_hz")
        if isinstance(recorded_rate, (int, float)) and abs(recorded_rate - self.rate_hz) > 1e-9:
            raise AdapterError(
                f"replay: {self.world} was recorded at {recorded_rate:g} Hz but the mission "
                f"ticks at {self.rate_hz:g} Hz; the ticks would not line up",
                hint="replay on a mission with the recorded rate")
        self.header = header
        self.truncated = data.truncated
        self._tables: dict[float, dict[str, Any]] = dict(data.observations())
        if not self._tables:
            raise AdapterError(f"replay: {self.world} holds no observations")
        self._times = sorted(self._tables)
        self._events: dict[float, list[str]] = {}
        for r in data.of_type("event"):
            self._events.setdefault(float(r["t"]), []).append(str(r["event"]))
        self._catalogue = _catalogue(header.get("signals"), self._tables[self._times[0]])
        caps = header.get("capabilities")
        self._capabilities = frozenset(str(c) for c in caps) if isinstance(caps, list) \
            else frozenset()
        self.commands_seen = 0

    def signals(self) -> SignalCatalogue:
        return self._catalogue

    def capabilities(self) -> frozenset[str]:
        return self._capabilities

    @property
    def end_s(self) -> float:
        """The time of the last recorded observation."""
        return self._times[-1]

    def _key(self, t: float) -> float | None:
        if t in self._tables:
            return t
        i = bisect.bisect_left(self._times, t - _SLACK_S)
        if i < len(self._times) and abs(self._times[i] - t) <= _SLACK_S:
            return self._times[i]
        return None

    def observe(self, t: float) -> Mapping[str, Any]:
        key = self._key(t)
        if key is None:
            raise AdapterError(
                f"replay: {self.world} has no observation at t={t:g} s (it holds "
                f"{self._times[0]:g} to {self._times[-1]:g} s"
                f"{', and was cut off' if self.truncated else ''})")
        return dict(self._tables[key])

    def poll_events(self, t: float) -> Sequence[str]:
        key = self._key(t)
        return tuple(self._events.get(key, ())) if key is not None else ()

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        # Nothing to drive: the recorded world already happened.
        self.commands_seen += 1


def _catalogue(specs: Any, first: Mapping[str, Any]) -> SignalCatalogue:
    """The recorded adapter's catalogue; for a log without one, the standard signals seen."""
    if isinstance(specs, list):
        try:
            return SignalCatalogue(
                SignalSpec(s["name"], SignalType(s["type"]), s.get("unit", ""),
                           s.get("doc", ""), s.get("source", "adapter"))
                for s in specs)
        except (KeyError, TypeError, ValueError) as exc:
            raise AdapterError(f"replay: the log's signal catalogue is damaged: {exc}") from None
    return SignalCatalogue(spec for name, spec in STANDARD_SIGNALS.items() if name in first)
