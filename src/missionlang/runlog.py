"""The run log: one JSON object per line, written and flushed record by record.

Owns the record format (docs/running.md), the writer and the reader. A run writes a ``header``
(provenance: missionlang version, mission file hashes, plugin versions, params, seed, adapter,
rate), then per tick an ``obs`` record (the adapter's signals that changed since the previous
one, so the file stays small) and, when they happen, ``event``, ``transition``, ``outcome``,
``unhandled_event``, ``fault``, ``log`` and ``overrun`` records, ``telemetry`` at a configurable
rate, and an ``end`` record with the run summary. Each record is flushed as soon as it is
written, so a process killed at any moment leaves a valid prefix; :func:`read_log` drops a
truncated last line and says so.

Every line is strict JSON (jq, Node and any JSON parser read it). A non-finite number (a sensor
NaN) is written as ``null``, and the record says where and what it was in its ``nonfinite``
key: JSON Pointers to ``"NaN"``, ``"Infinity"`` or ``"-Infinity"``, e.g.
``"nonfinite": {"/signals/imu.accel": "NaN"}``. :func:`read_log` puts the floats back, so the
replay adapter gets exactly what the adapter published.

Imports nothing of missionlang (the runner turns interpreter records into dicts), so the replay
adapter can read logs; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO, Any

__all__ = ["LOG_FORMAT", "NONFINITE_KEY", "RECORD_TYPES", "RunLogData", "RunLogError",
           "RunLogWriter", "encode_record", "read_log"]

LOG_FORMAT = 1  # bumped when a record changes shape; the replay adapter checks it

RECORD_TYPES = frozenset({"header", "obs", "event", "transition", "outcome", "unhandled_event",
                          "fault", "log", "overrun", "telemetry", "last_resort", "health",
                          "end"})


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


NONFINITE_KEY = "nonfinite"
_NONFINITE_TEXT = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def _pointer_part(key: object) -> str:
    return str(key).replace("~", "~0").replace("/", "~1")


def _finite_copy(obj: Any, pointer: str, found: dict[str, str]) -> Any:
    """``obj`` with every non-finite float replaced by None, its JSON Pointer noted in found."""
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj
        found[pointer] = "NaN" if math.isnan(obj) else ("Infinity" if obj > 0 else "-Infinity")
        return None
    if isinstance(obj, (str, int, bool)) or obj is None:
        return obj
    if isinstance(obj, Mapping):
        return {str(k): _finite_copy(v, f"{pointer}/{_pointer_part(k)}", found)
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_copy(v, f"{pointer}/{i}", found) for i, v in enumerate(obj)]
    converted = _default(obj)
    if isinstance(converted, str) and not isinstance(obj, (enum.Enum, Path)):
        return converted
    return _finite_copy(converted, pointer, found)


def encode_record(record: Mapping[str, Any]) -> str:
    """One record as one line of strict JSON (no NaN or Infinity: see the module docstring)."""
    try:
        return json.dumps(record, separators=(",", ":"), default=_default, allow_nan=False)
    except ValueError:  # a non-finite float somewhere: the rare, slower path
        found: dict[str, str] = {}
        clean = _finite_copy(record, "", found)
        clean[NONFINITE_KEY] = found
        return json.dumps(clean, separators=(",", ":"), allow_nan=False)


def _restore_nonfinite(record: dict[str, Any]) -> None:
    marks = record.pop(NONFINITE_KEY, None)
    if not isinstance(marks, dict):
        return
    for pointer, text in marks.items():
        value = _NONFINITE_TEXT.get(text)
        parts = [p.replace("~1", "/").replace("~0", "~") for p in str(pointer).split("/")[1:]]
        if value is None or not parts:
            continue
        target: Any = record
        try:
            for part in parts[:-1]:
                target = target[int(part)] if isinstance(target, list) else target[part]
            last = parts[-1]
            if isinstance(target, list):
                target[int(last)] = value
            elif isinstance(target, dict) and last in target:
                target[last] = value
        except (KeyError, IndexError, ValueError, TypeError):
            continue  # a mark that points nowhere: the value stays null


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
        self._file.write(encode_record(record) + "\n")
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
        if NONFINITE_KEY in record:
            _restore_nonfinite(record)
        records.append(record)
    if not records or records[0]["type"] != "header":
        raise RunLogError(f"{p}: not a missionlang run log (no header record)")
    return RunLogData(p, records[0], records[1:], truncated)

