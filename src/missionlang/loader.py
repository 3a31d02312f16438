"""Strict YAML loader: mission text to plain data plus a source map, or diagnostics.

Owns reading a file (size bound, UTF-8), the strict YAML rules (safe scalars only, no object
tags, no duplicate keys, only ``true``/``false`` as booleans, bounded aliases and nesting, no
NaN/inf) and the map from JSON paths to line/column. It builds the data itself from the YAML
event stream, iteratively, so a deep or alias-bomb file cannot exhaust the stack or memory.
Imports only the diagnostics module; must not import schema, compiler or anything later.
"""

from __future__ import annotations

import errno
import math
import os
import re
import stat
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from missionlang.diagnostics import Diagnostic, JsonPath

MAX_FILE_BYTES = 2 * 1024 * 1024
MAX_DEPTH = 64
# Nodes the data may hold once every alias is expanded; a 500-state mission is ~20k.
MAX_EXPANDED_NODES = 200_000
#: Characters of a string that count as one value towards MAX_EXPANDED_NODES.
_CHARS_PER_VALUE = 256

_Parser = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

_CORE_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
    "tag:yaml.org,2002:seq",
    "tag:yaml.org,2002:map",
}
_WORDS: dict[str, object] = {"": None, "~": None, "null": None, "true": True, "false": False}
# y and n stay text: they are coordinate keys in goal poses.
_YAML11_BOOLS = {"yes", "no", "on", "off", "true", "false"}
_INT = re.compile(r"[-+]?[0-9]+\Z")
_HEX = re.compile(r"0x[0-9a-fA-F]+\Z")
_OCT = re.compile(r"0o[0-7]+\Z")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?\Z")
_MAX_INT = 10**300  # a larger integer is no quantity a mission means
_NONFINITE = re.compile(r"[-+]?\.(inf|Inf|INF|nan|NaN|NAN)\Z")


class Mark(NamedTuple):
    """A position in the file, both 1-based (a tuple: there are many of them)."""

    line: int
    column: int


@dataclass
class SourceMap:
    """Where each value (and each mapping key) of the data stands in the file."""

    file: str
    lines: list[str]
    values: dict[JsonPath, Mark] = field(default_factory=dict)
    keys: dict[JsonPath, Mark] = field(default_factory=dict)

    def mark(self, path: JsonPath, *, key: bool = False) -> Mark:
        """The mark of ``path``, or of its nearest ancestor that has one (aliases have none)."""
        table = self.keys if key else self.values
        p = tuple(path)
        if key and p in table:
            return table[p]
        while p:
            if p in self.values:
                return self.values[p]
            p = p[:-1]
        return self.values.get((), Mark(1, 1))

    def line_text(self, line: int) -> str | None:
        if 1 <= line <= len(self.lines):
            return self.lines[line - 1]
        return None

    def diagnostic(
        self,
        path: JsonPath,
        code: str,
        message: str,
        *,
        hint: str | None = None,
        key: bool = False,
        column_offset: int = 0,
    ) -> Diagnostic:
        m = self.mark(path, key=key)
        return Diagnostic(
            file=self.file,
            line=m.line,
            column=m.column + column_offset,
            code=code,
            message=message,
            path=tuple(path),
            hint=hint,
            source_line=self.line_text(m.line),
        )


@dataclass
class Loaded:
    data: object
    source: SourceMap
    diagnostics: list[Diagnostic]

    @property
    def ok(self) -> bool:
        return not self.diagnostics


class _Stop(Exception):
    """Ends loading at the first problem that makes the rest of the stream meaningless."""


def path_problem(path: Path | str, *, folder_ok: bool = False) -> str | None:
    """Why ``path`` cannot be read as an input file (None when it can): a NUL byte in it, a
    loop of symbolic links, nothing there, or something that is not a regular file (a
    folder unless ``folder_ok``, a device such as /dev/zero, a FIFO, a socket), which a read
    could block on or never finish."""
    text = str(path)
    if "\x00" in text:
        return f"the path {text!r} contains a NUL byte"
    try:
        mode = os.stat(text).st_mode
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return f"{text}: a loop of symbolic links"
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            return f"no such file or folder: {text}" if folder_ok else f"no such file: {text}"
        return f"{text}: {exc.strerror or exc}"
    except ValueError as exc:  # an embedded NUL the check above did not see (bytes paths)
        return f"{text}: {exc}"
    if stat.S_ISREG(mode) or (folder_ok and stat.S_ISDIR(mode)):
        return None
    what = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
    return f"{text} is {what}, not a file that can be read"


def read_source(path: Path, display: str | None = None) -> tuple[str | None, list[Diagnostic]]:
    """Read a regular file as UTF-8 text within the size bound (never a device or a FIFO,
    never more than the bound)."""
    name = display or str(path)
    problem = path_problem(path)
    if problem is not None:
        return None, [Diagnostic(name, 0, 0, "ML112", f"cannot read the file: {problem}")]
    try:
        size = path.stat().st_size
    except OSError as exc:
        return None, [Diagnostic(name, 0, 0, "ML112", f"cannot read the file: {exc.strerror}")]
    if size > MAX_FILE_BYTES:
        return None, [
            Diagnostic(
                name, 0, 0, "ML106",
                f"the file is {size / 2**20:.1f} MiB; mission files are limited to "
                f"{MAX_FILE_BYTES // (1024 * 1024)} MiB",
                hint="split the mission into sub-missions with 'use:'",
            )
        ]
    try:
        with open(path, "rb") as handle:  # bounded: a file that grows is cut at the limit
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        return None, [Diagnostic(name, 0, 0, "ML112", f"cannot read the file: {exc.strerror}")]
    return decode(raw, name)


def decode(raw: bytes, name: str) -> tuple[str | None, list[Diagnostic]]:
    if len(raw) > MAX_FILE_BYTES:
        return None, [Diagnostic(name, 0, 0, "ML106", "the file is larger than "
                                 f"{MAX_FILE_BYTES // (1024 * 1024)} MiB")]
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        return raw.decode("utf-8"), []
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        text_line = before[before.rfind(b"\n") + 1 :].decode("utf-8", "replace")
        return None, [
            Diagnostic(
                name, line, col, "ML109",
                f"the file is not valid UTF-8 (byte 0x{raw[exc.start]:02x})",
                hint="save the file as UTF-8",
                source_line=text_line,
            )
        ]


def load_file(path: Path | str, display: str | None = None) -> Loaded:
    p = Path(path)
    name = display or str(path)
    text, problems = read_source(p, name)
    if text is None:
        return Loaded(None, SourceMap(name, []), problems)
    return load_text(text, name)


def load_text(text: str, name: str = "<string>") -> Loaded:
    source = SourceMap(name, text.splitlines())
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        return Loaded(None, source, [Diagnostic(name, 0, 0, "ML106", "the text is larger than "
                                                f"{MAX_FILE_BYTES // (1024 * 1024)} MiB")])
    builder = _Builder(source)
    deep = _flow_too_deep(text)
    if deep is not None:
        line, col = deep
        return Loaded(None, source, [Diagnostic(
            name, line, col, "ML107", f"nesting deeper than {MAX_DEPTH} levels",
            hint="mission files are shallow; split deep structures into states",
            source_line=source.line_text(line))])
    try:
        builder.run(text)
    except _Stop:
        pass
    except yaml.MarkedYAMLError as exc:
        builder.problems.append(_yaml_error(exc, source))
    except yaml.YAMLError as exc:  # unmarked reader errors, e.g. control characters
        builder.problems.append(Diagnostic(name, 0, 0, "ML100", f"YAML error: {exc}"))
    if not builder.problems and builder.documents == 0:
        builder.problems.append(
            Diagnostic(
                name, 0, 0, "ML108", "the file is empty",
                hint="a mission needs at least 'missionlang', 'name', 'initial' and 'states'",
            )
        )
    return Loaded(builder.data if not builder.problems else None, source, builder.problems)


def _flow_too_deep(text: str) -> tuple[int, int] | None:
    """Where ``[``/``{`` nesting first passes MAX_DEPTH, or None.

    libyaml scans flow collections far ahead of the events it hands out (a '[' might start a
    key), so a deep flow file would otherwise stop inside libyaml, at a place and with a message
    that depend on its version. Brackets in quotes and comments are skipped; the scan only runs
    when the text holds that many opening brackets at all.
    """
    if text.count("[") + text.count("{") <= MAX_DEPTH:
        return None
    depth = 0
    quote = ""
    line, col = 1, 0
    prev = "\n"
    comment = False
    for ch in text:
        col += 1
        if ch == "\n":
            line, col, comment, prev = line + 1, 0, False, ch
            continue
        if comment:
            continue
        if quote:
            if ch == quote:
                quote = ""
        elif ch == "#" and prev in " \t\n":
            comment = True
        elif ch in "'\"" and prev in " \t\n[{,:":
            quote = ch
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                return line, col
        elif ch in "]}":
            depth = max(0, depth - 1)
        prev = ch
    return None


def _yaml_error(exc: yaml.MarkedYAMLError, source: SourceMap) -> Diagnostic:
    mark = exc.problem_mark or exc.context_mark
    line = mark.line + 1 if mark else 0
    col = mark.column + 1 if mark else 0
    problem = (exc.problem or "syntax error").strip()
    if "maximum nesting depth" in problem:
        return Diagnostic(source.file, line, col, "ML107", f"nesting deeper than {MAX_DEPTH} "
                          "levels", hint="mission files are shallow; split deep structures "
                          "into states", source_line=source.line_text(line))
    text = source.line_text(line) or ""
    indent = text[: len(text) - len(text.lstrip(" \t"))]
    if "\t" in indent or "'\\t'" in problem:
        if "\t" in indent:
            col = indent.index("\t") + 1
        return Diagnostic(
            source.file, line, col, "ML101", "tab character used for indentation",
            hint="YAML indents with spaces only; replace tabs with spaces",
            source_line=source.line_text(line),
        )
    context = (exc.context or "").strip()
    opened = exc.context_mark
    if opened is not None and ("flow mapping" in context or "flow sequence" in context):
        # The unclosed bracket is where the mistake is; PyYAML reports where it gave up.
        bracket = "{" if "mapping" in context else "["
        closer = "}" if bracket == "{" else "]"
        o_line, o_col = opened.line + 1, opened.column + 1
        return Diagnostic(
            source.file, o_line, o_col, "ML100",
            f"YAML syntax error: this '{bracket}' is not closed ({problem} at line {line}, "
            f"column {col})",
            hint=f"close it with '{closer}', and quote text that contains ',' or ':'",
            source_line=source.line_text(o_line),
        )
    hint = None
    if "mapping values are not allowed" in problem:
        hint = "quote text that contains ': ', or check the indentation of this line"
    suffix = f" ({context})" if context else ""
    return Diagnostic(
        source.file, line, col, "ML100", f"YAML syntax error: {problem}{suffix}",
        hint=hint, source_line=source.line_text(line),
    )


class _Frame:
    __slots__ = ("container", "path", "key", "key_mark", "anchor", "size", "seen")

    def __init__(self, container: dict | list, path: JsonPath, anchor: str | None):
        self.container: Any = container
        self.path = path
        self.key: Any = _NO_KEY
        self.key_mark: Mark | None = None
        self.anchor = anchor
        self.size = 1
        self.seen: dict[str, Mark] = {}


_NO_KEY = object()


class _Builder:
    """Builds plain data from PyYAML events, with an explicit stack."""

    def __init__(self, source: SourceMap):
        self.source = source
        self.problems: list[Diagnostic] = []
        self.data: object = None
        self.documents = 0
        self.stack: list[_Frame] = []
        self.anchors: dict[str, tuple[object, int]] = {}
        self.expanded = 0

    def fail(self, mark: Any, code: str, message: str,
             hint: str | None = None, path: JsonPath = (), stop: bool = False) -> None:
        if isinstance(mark, Mark):
            line, col = mark.line, mark.column
        elif mark is not None:
            line, col = mark.line + 1, mark.column + 1
        else:
            line, col = 0, 0
        self.problems.append(Diagnostic(self.source.file, line, col, code, message, path, hint,
                                        source_line=self.source.line_text(line)))
        if stop:
            raise _Stop

    def run(self, text: str) -> None:
        handlers: dict[type, Any] = {
            yaml.ScalarEvent: self.scalar,
            yaml.MappingStartEvent: self.start,
            yaml.SequenceStartEvent: self.start,
            yaml.MappingEndEvent: self.end,
            yaml.SequenceEndEvent: self.end,
            yaml.AliasEvent: self.alias,
            yaml.DocumentStartEvent: self.document,
        }
        for event in yaml.parse(text, Loader=_Parser):
            handler = handlers.get(type(event))
            if handler is not None:
                handler(event)
        if self.documents == 1 and self.data is None and not self.problems:
            # An empty document ("" or only comments) parses as a null scalar.
            self.documents = 0

    def document(self, event: Any) -> None:
        self.documents += 1
        if self.documents > 1:
            self.fail(event.start_mark, "ML110", "the file holds more than one YAML document",
                      hint="a mission file is a single document; remove the '---' separator",
                      stop=True)
        self.anchors.clear()

    # --- placing a finished value into the current container ---
    def _child_path(self) -> JsonPath:
        if not self.stack:
            return ()
        top = self.stack[-1]
        if isinstance(top.container, list):
            return (*top.path, len(top.container))
        return (*top.path, str(top.key))

    def place(self, value: object, mark: Any, size: int, anchor: str | None,
              is_key_candidate: bool = False) -> None:
        if anchor is not None:
            self.anchors[anchor] = (value, size)
        if not self.stack:
            self.data = value
            return
        top = self.stack[-1]
        top.size += size
        if isinstance(top.container, list):
            top.container.append(value)
            return
        if top.key is _NO_KEY:
            self.set_key(top, value, mark)
            return
        top.container[top.key] = value  # type: ignore[index]
        top.key = _NO_KEY

    def set_key(self, top: _Frame, value: object, mark: Any) -> None:
        if value == "<<":
            self.fail(mark, "ML113", "merge keys ('<<') are not supported",
                      hint="write the keys out, or share values with params and sub-missions",
                      path=top.path)
        if isinstance(value, (dict, list)):
            self.fail(mark, "ML100", "a mapping key must be a plain value, not a "
                      "mapping or a list", path=top.path, stop=True)
        if value is None or isinstance(value, bool):
            value = "null" if value is None else str(value).lower()
        key = str(value) if not isinstance(value, str) else value
        m = Mark(mark.line + 1, mark.column + 1)
        if key in top.seen:
            first = top.seen[key]
            self.fail(m, "ML102", f"duplicate key '{key}' (first defined at line {first.line})",
                      hint="each key may appear once in a mapping; merge or rename one",
                      path=(*top.path, key))
            key = f"{key}\x00dup{m.line}:{m.column}"  # keep going; the data is discarded anyway
        top.seen[key] = m
        top.key = key
        top.key_mark = m
        key_path = (*top.path, key)
        self.source.keys[key_path] = m

    # --- events ---
    def check_tag(self, event: Any) -> None:
        tag = getattr(event, "tag", None)
        if tag and tag not in ("!", "?") and tag not in _CORE_TAGS:
            shown = tag.replace("tag:yaml.org,2002:", "!!")
            self.fail(event.start_mark, "ML104", f"tag '{shown}' is not allowed",
                      hint="mission files are plain data: remove the tag", path=self._child_path())

    def count(self, n: int, mark: Any) -> None:
        self.expanded += n
        if self.expanded > MAX_EXPANDED_NODES:
            self.fail(mark, "ML105", f"the document expands to more than {MAX_EXPANDED_NODES} "
                      "values (alias expansion or sheer size)",
                      hint="aliases may not multiply the document (a 'billion laughs' file); "
                      "write the values out or use params", stop=True)

    def start(self, event: Any) -> None:
        self.check_tag(event)
        if len(self.stack) >= MAX_DEPTH:
            self.fail(event.start_mark, "ML107", f"nesting deeper than {MAX_DEPTH} levels",
                      hint="mission files are shallow; split deep structures into states",
                      stop=True)
        path = self._child_path()
        top = self.stack[-1] if self.stack else None
        if top is not None and isinstance(top.container, dict) and top.key is _NO_KEY:
            self.fail(event.start_mark, "ML100", "a mapping key must be a plain value, "
                      "not a mapping or a list", path=top.path, stop=True)
        self.source.values[path] = Mark(event.start_mark.line + 1, event.start_mark.column + 1)
        container: dict | list = {} if isinstance(event, yaml.MappingStartEvent) else []
        self.count(1, event.start_mark)
        self.stack.append(_Frame(container, path, event.anchor))

    def end(self, event: object = None) -> None:
        frame = self.stack.pop()
        mark = self.source.values[frame.path]
        fake = yaml.Mark("", 0, mark.line - 1, mark.column - 1, None, None)  # type: ignore[arg-type]
        self.place(frame.container, fake, frame.size, frame.anchor)

    def scalar(self, event: Any) -> None:
        # The hot path of loading: one call per scalar, little else.
        if event.tag is not None:
            self.check_tag(event)
        stack = self.stack
        mark = event.start_mark
        self.expanded += 1
        if self.expanded > MAX_EXPANDED_NODES:
            self.count(0, mark)
        # A long string counts as many values, so that aliases of it cannot multiply memory
        # (one 500 KB string aliased 1,000 times would be 500 MB of text).
        weight = 1 + len(event.value) // _CHARS_PER_VALUE
        if not stack:
            value = self.resolve(event, ())
            self.source.values[()] = Mark(mark.line + 1, mark.column + 1)
            self.place(value, mark, weight, event.anchor)
            return
        top = stack[-1]
        container = top.container
        top.size += weight
        if type(container) is list:
            path = (*top.path, len(container))
            value = self.resolve(event, path)
            self.source.values[path] = Mark(mark.line + 1, mark.column + 1)
            container.append(value)
        elif top.key is _NO_KEY:
            value = self.resolve(event, (*top.path, event.value))
            self.set_key(top, value, mark)
        else:
            path = (*top.path, top.key)
            value = self.resolve(event, path)
            self.source.values[path] = Mark(mark.line + 1, mark.column + 1)
            container[top.key] = value
            top.key = _NO_KEY
        if event.anchor is not None:
            self.anchors[event.anchor] = (value, weight)

    def alias(self, event: Any) -> None:
        if event.anchor not in self.anchors:
            self.fail(event.start_mark, "ML100", f"alias '*{event.anchor}' refers to no anchor",
                      stop=True)
        value, size = self.anchors[event.anchor]
        self.count(size, event.start_mark)
        path = self._child_path()
        top = self.stack[-1] if self.stack else None
        if not (top is not None and isinstance(top.container, dict) and top.key is _NO_KEY):
            self.source.values[path] = Mark(event.start_mark.line + 1, event.start_mark.column + 1)
        self.place(value, event.start_mark, size, None)

    def resolve(self, event: Any, path: JsonPath) -> object:
        text = event.value
        tag = event.tag
        if tag == "tag:yaml.org,2002:str" or event.style not in (None, "") and tag in (None, "!"):
            return text
        if not (event.implicit[0] or tag in _CORE_TAGS):
            return text
        if text in _WORDS:
            return _WORDS[text]
        first = text[:1]
        if first.isdigit() or first in "+-.":
            if _INT.match(text) or _HEX.match(text) or _OCT.match(text):
                number_int = (int(text) if _INT.match(text) else int(text, 16)
                              if _HEX.match(text) else int(text[2:], 8))
                if abs(number_int) > _MAX_INT:  # float() of it would overflow or be inf
                    self.fail(event.start_mark, "ML111", f"'{text[:40]}"
                              f"{'...' if len(text) > 40 else ''}' is too large to be a finite "
                              "number", hint="numbers in mission files stay below 1e300",
                              path=path)
                    return 0
                return number_int
            if _FLOAT.match(text):
                number = float(text)
                if math.isinf(number):
                    self.fail(event.start_mark, "ML111", f"'{text}' is too large to be a finite "
                              "number", hint="NaN and infinity are not allowed in mission files",
                              path=path)
                    return 0.0
                return number
            if _NONFINITE.match(text):
                self.fail(event.start_mark, "ML111", f"'{text}' is not a finite number",
                          hint="NaN and infinity are not allowed in mission files", path=path)
                return 0.0
            return text
        if len(text) <= 5 and text.lower() in _YAML11_BOOLS:
            top = self.stack[-1] if self.stack else None
            if top is not None and type(top.container) is dict and top.key is _NO_KEY:
                self.fail(event.start_mark, "ML103", f"key '{text}' would be read as a boolean "
                          "by YAML 1.1 tools", hint=f"quote it (\"{text}\":) if you mean the "
                          "word", path=path)
            else:
                self.fail(event.start_mark, "ML103", f"'{text}' is not a boolean in "
                          "missionlang", hint="write true or false; quote it "
                          f"(\"{text}\") if you mean the word", path=path)
            return text
        return text


def first_line_comment(text_lines: Sequence[str]) -> str | None:
    return text_lines[0] if text_lines and text_lines[0].startswith("#") else None
