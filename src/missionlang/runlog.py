"""The run log: one JSON object per line, written and flushed record by record.

Owns the record format (docs/running.md), the writer and the reader. A run writes a ``header``
(provenance: missionlang version, mission file hashes, plugin versions, params, seed, adapter,
rate), then per tick an ``obs`` record (the adapter's signals that changed since the previous
one, so the file stays small) and, when they happen, ``event``, ``transition``, ``outcome``,
``unhandled_event``, ``fault``, ``log`` and ``overrun`` records, ``telemetry`` at a configurable
rate, and an ``end`` record with the run summary. Each record is flushed as soon as it is
written, so a process killed at any moment leaves a valid prefix; :func:`read_log` drops a
truncated last line and says so.

Non-finite numbers (a sensor NaN) are written as Python's json writes them (``NaN``,
``Infinity``), so the replay adapter gets back exactly what the adapter published.

Imports nothing of missionlang (the runner turns interpreter records into dicts), so the replay
adapter can read logs; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import enum
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO, Any

__all__ = ["LOG_FORMAT", "RECORD_TYPES", "RunLogData", "RunLogError", "RunLogWriter",
           "read_log"]

LOG_FORMAT = 1  # bumped when a record changes shape; the replay adapter checks it

RECORD_TYPES = frozenset({"header", "obs", "event", "transition", "outcome", "unhandled_event",
                          "fault", "log", "overrun", "telemetry", "end"})


class RunLogError(Exception):
    """A file that is not a run log, or a damaged one (beyond a truncated last line)."""


def _default(obj: Any) -> Any:
    # The log must never stop a run: anything json cannot write becomes readable text.
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, (set, frozenset)):
        return sorted(obj, key=str)
    if isinstance(obj, Path):
        return str(obj)
    tolist = getattr(obj, "tolist", None)  # numpy arrays and scalars
    if callable(tolist):
        return tolist()
    if isinstance(obj, Mapping):
        return dict(obj)
    return repr(obj)


class RunLogWriter:
    """Appends records to a JSON Lines file, flushing after each one."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.records = 0
        self._file: IO[str] | None = open(  # closed in close(): the writer outlives a block
            self.path, "w", encoding="utf-8", newline="\n")

    def write(self, record: Mapping[str, Any]) -> None:
        if self._file is None:
            raise RunLogError(f"{self.path}: the run log is closed")
        # One write call per record, newline included: a kill leaves whole lines and at most
        # one partial last line.
        self._file.write(json.dumps(record, separators=(",", ":"), default=_default) + "\n")
        self._file.flush()
        self.records += 1

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    @property
    def closed(self) -> bool:
        return self._file is None

    def __enter__(self) -> RunLogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


@dataclass
class RunLogData:
    """A run log as read back: the header, every later record in order, and whether the last
    line was cut off (a killed run)."""

    path: Path
    header: dict[str, Any]
    records: list[dict[str, Any]] = field(default_factory=list)
    truncated: bool = False

    @property
    def end(self) -> dict[str, Any] | None:
        """The final summary record, or None when the run did not finish writing it."""
        if self.records and self.records[-1].get("type") == "end":
            return self.records[-1]
        return None

    @property
    def complete(self) -> bool:
        return self.end is not None

    def of_type(self, kind: str) -> list[dict[str, Any]]:
        return [r for r in self.records if r.get("type") == kind]

    def transitions(self) -> list[dict[str, Any]]:
        return self.of_type("transition")

    def observations(self) -> Iterator[tuple[float, dict[str, Any]]]:
        """``(t, full signal table)`` per tick, rebuilt from the change-only obs records."""
        table: dict[str, Any] = {}
        for r in self.records:
            if r.get("type") == "obs":
                for name in r.get("removed") or ():
                    table.pop(name, None)
                table.update(r.get("signals") or {})
                yield float(r["t"]), dict(table)


def read_log(path: str | Path) -> RunLogData:
    """Read a run log. A last line that does not parse (the process was killed while writing
    it) is dropped and ``truncated`` is set; any other bad line is a RunLogError."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise RunLogError(f"{p}: cannot read the run log: {exc.strerror}") from None
    lines = text.split("\n")
    # Index of the last line holding anything: only that one may be cut off.
    last = max((i for i, line in enumerate(lines) if line.strip()), default=-1)
    records: list[dict[str, Any]] = []
    truncated = False
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except ValueError:
            if i == last:
                truncated = True
                break
            raise RunLogError(f"{p}:{i + 1}: not a JSON record") from None
        if not isinstance(record, dict) or not isinstance(record.get("type"), str):
            raise RunLogError(f"{p}:{i + 1}: a run-log record is a JSON object with a 'type'")
        records.append(record)
    if not records or records[0]["type"] != "header":
        raise RunLogError(f"{p}: not a missionlang run log (no header record)")
    return RunLogData(p, records[0], records[1:], truncated)

