"""Diagnostics: one problem found in a mission file, and how it is shown to a person or a tool.

Owns the Diagnostic record, the source lines used for the caret display, and the text, JSON and
GitHub-annotation renderings. Imports nothing of the rest of missionlang: every stage (loader,
schema, compiler, linter) produces these.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import Enum

JsonPath = tuple[str | int, ...]


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


@dataclass(frozen=True)
class Diagnostic:
    """A problem with its place: 1-based line and column; line 0 means "the whole file"."""

    file: str
    line: int
    column: int
    code: str
    message: str
    path: JsonPath = ()
    hint: str | None = None
    severity: Severity = Severity.ERROR
    source_line: str | None = field(default=None, compare=False)

    @property
    def json_path(self) -> str:
        return format_path(self.path)

    def to_json(self) -> dict[str, object]:
        return {
            "file": self.file,
            "line": self.line,
            "column": self.column,
            "path": self.json_path,
            "code": self.code,
            "severity": self.severity.value,
            "message": self.message,
            "hint": self.hint,
        }


class MissionError(Exception):
    """Raised by library entry points when a file has problems; carries all of them."""

    def __init__(self, diagnostics: Sequence[Diagnostic]):
        self.diagnostics = list(diagnostics)
        first = self.diagnostics[0] if self.diagnostics else None
        text = render_one(first) if first else "mission error"
        super().__init__(text if len(self.diagnostics) == 1 else f"{text} (+{len(self) - 1} more)")

    def __len__(self) -> int:
        return len(self.diagnostics)


def format_path(path: JsonPath) -> str:
    """JSONPath-like text: ``$.states.pick.transitions[0].to``."""
    out = "$"
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part.isidentifier():
            out += f".{part}"
        else:
            out += f"[{json.dumps(part)}]"
    return out


def did_you_mean(name: str, choices: Iterable[str], n: int = 3) -> list[str]:
    return difflib.get_close_matches(name, list(choices), n=n, cutoff=0.6)


def suggestion_hint(name: str, choices: Iterable[str], noun: str, limit: int = 12) -> str:
    """'did you mean X?' when something is close, then the allowed set (cut to ``limit``)."""
    allowed = sorted(set(choices))
    close = did_you_mean(name, allowed)
    parts = []
    if close:
        parts.append("did you mean " + " or ".join(f"'{c}'" for c in close) + "?")
    elif not allowed:
        return f"no {noun} are defined."
    shown = ", ".join(allowed[:limit]) + (", ..." if len(allowed) > limit else "")
    parts.append(f"known {noun}: {shown}.")
    return " ".join(parts)


def render_one(d: Diagnostic) -> str:
    where = f"{d.file}:{d.line}:{d.column}" if d.line else d.file
    sev = "" if d.severity is Severity.ERROR else f"{d.severity.value}: "
    return f"{where}: {d.code}: {sev}{d.message}"


def render_text(diagnostics: Sequence[Diagnostic], *, context: bool = True) -> str:
    """Human form: the location line, the JSON path, the source line with a caret, the hint."""
    lines: list[str] = []
    for d in diagnostics:
        lines.append(render_one(d))
        if not context:
            continue
        if d.path:
            lines.append(f"    at {d.json_path}")
        if d.source_line is not None and d.line:
            src = d.source_line.rstrip("\n").replace("\t", " ")
            if len(src) > 160:
                src = src[:157] + "..."
            lines.append(f"    {d.line:>4} | {src}")
            caret_col = max(1, min(d.column, len(src) + 1))
            lines.append("         | " + " " * (caret_col - 1) + "^")
        if d.hint:
            lines.append(f"    hint: {d.hint}")
    return "\n".join(lines)


def render_json(diagnostics: Sequence[Diagnostic]) -> str:
    return json.dumps([d.to_json() for d in diagnostics], indent=2)


def _github_escape(text: str, *, prop: bool = False) -> str:
    text = text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    if prop:
        text = text.replace(":", "%3A").replace(",", "%2C")
    return text


def render_github(diagnostics: Sequence[Diagnostic]) -> str:
    """GitHub Actions workflow commands: ``::error file=F,line=L,col=C,title=CODE::message``."""
    out = []
    kind = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.NOTE: "notice"}
    for d in diagnostics:
        props = [f"file={_github_escape(d.file, prop=True)}"]
        if d.line:
            props += [f"line={d.line}", f"col={d.column}"]
        props.append(f"title={_github_escape(d.code, prop=True)}")
        msg = d.message + (f" (hint: {d.hint})" if d.hint else "")
        out.append(f"::{kind[d.severity]} {','.join(props)}::{_github_escape(msg)}")
    return "\n".join(out)
