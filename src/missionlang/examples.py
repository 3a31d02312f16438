"""The shipped example missions and scenarios, copied into a folder of the user's.

The examples are the repository's ``missions/`` (with ``lib/`` and ``worlds/``) and
``scenarios/``, shipped inside the package (missionlang.resources). ``copy_examples`` lays them
out so that a user with only the wheel can run them at once::

    DIR/pick_place.yaml ...     the missions           (missions/*.yaml)
    DIR/lib/ DIR/worlds/        sub-missions, worlds   (missions/lib, missions/worlds)
    DIR/scenarios/              scenario tests         (scenarios/)
    DIR/schemas/                the JSON Schemas, for editors

Paths inside the copies are rewritten for that layout: the editor modeline
(``# yaml-language-server: $schema=...``) names DIR/schemas, and a scenario's top-level
``mission:`` and ``world:`` name the copied files. Nothing else in a file changes.
Standard library only.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from missionlang.resources import examples_dir, resource_dir

__all__ = ["Example", "ExamplesError", "copy_examples", "list_examples"]

_MODELINE = re.compile(r"^(# yaml-language-server: \$schema=)(\S+)$", re.M)
_TOP_PATH = re.compile(r"^(mission|world):([ \t]+)(\S+)(.*)$", re.M)
_DESCRIPTION = re.compile(r"^description:[ \t]*(?:>-?|\|-?)?[ \t]*\n?((?:[ \t]+.*\n?)+|.*)",
                          re.M)

_SENTENCE_END = re.compile(r"\.\s+(?=[A-Z])")  # not 'Fig. 6'
_LONGEST = 100


class ExamplesError(Exception):
    """The examples could not be copied (a file in the way, a folder that cannot be written)."""

    def __init__(self, message: str, hint: str = "") -> None:
        super().__init__(message)
        self.hint = hint


@dataclass(frozen=True)
class Example:
    path: str  # relative to the destination folder, with '/' separators
    kind: str  # mission, sub-mission, world, scenario, schema
    description: str  # the file's first sentence of 'description:' ('' when it has none)


def _sources() -> list[tuple[Path, str, str]]:
    """(source file, destination relative path, kind) for every shipped example file."""
    missions, scenarios = examples_dir()
    out: list[tuple[Path, str, str]] = []
    for root, prefix in ((missions, ""), (scenarios, "scenarios/")):
        for f in sorted(root.rglob("*")):
            if not f.is_file() or f.suffix not in (".yaml", ".yml"):
                continue
            rel = f.relative_to(root).as_posix()
            parts = rel.split("/")
            if "worlds" in parts[:-1]:
                kind = "world"
            elif prefix:
                kind = "scenario"
            elif parts[0] == "lib":
                kind = "sub-mission"
            else:
                kind = "mission"
            out.append((f, prefix + rel, kind))
    for f in sorted(resource_dir("schemas").glob("*.json")):
        out.append((f, f"schemas/{f.name}", "schema"))
    return out


def _description(text: str) -> str:
    m = _DESCRIPTION.search(text)
    if not m:
        return ""
    words = " ".join(m.group(1).split())
    end = _SENTENCE_END.search(words)
    sentence = words if end is None else words[:end.start() + 1]
    return sentence if len(sentence) <= _LONGEST else sentence[:_LONGEST - 3].rstrip() + "..."


def list_examples() -> list[Example]:
    """Every file ``copy_examples`` writes, in order, with its kind and description."""
    return [Example(rel, kind, _description(src.read_text("utf-8")) if kind != "schema" else "")
            for src, rel, kind in _sources()]


def _relative(target: Path, start: Path) -> str:
    return Path(os.path.relpath(target, start)).as_posix()


def _rewrite(text: str, src: Path, dest: Path, dest_root: Path,
             roots: list[tuple[Path, Path]]) -> str:
    """The file's text with its modeline and (for scenarios) mission/world paths laid out for
    the destination."""
    def modeline(m: re.Match[str]) -> str:
        name = m.group(2).rsplit("/", 1)[-1]
        return m.group(1) + _relative(dest_root / "schemas" / name, dest.parent)

    text = _MODELINE.sub(modeline, text, count=1)

    def top_path(m: re.Match[str]) -> str:
        value = m.group(3)
        quote = value[0] if value[:1] in "'\"" and value[-1:] == value[:1] else ""
        raw = value[1:-1] if quote else value
        target = (src.parent / raw).resolve()
        for src_root, dest_sub in roots:
            try:
                rel = target.relative_to(src_root)
            except ValueError:
                continue
            new = _relative(dest_sub / rel, dest.parent)
            return f"{m.group(1)}:{m.group(2)}{quote}{new}{quote}{m.group(4)}"
        return m.group(0)  # a path outside the examples: left as it is

    return _TOP_PATH.sub(top_path, text)


def copy_examples(dest: Path, force: bool = False) -> list[Path]:
    """Copy the examples into ``dest`` (created if needed). A file already there with other
    content is an error unless ``force``; one with the same content is left alone. Returns the
    files written. Nothing is written when a file is in the way."""
    missions, scenarios = examples_dir()
    dest = Path(dest)
    if "\0" in str(dest):
        raise ExamplesError(f"{str(dest)!r} is not a usable folder name (it holds a NUL byte)",
                            hint="give a plain folder name")
    if dest.exists() and not dest.is_dir():
        raise ExamplesError(f"{dest} exists and is not a folder",
                            hint="give a new folder, or an existing one")
    # the scenarios root first: a path under scenarios/ is not one under missions/
    roots = [(scenarios.resolve(), dest / "scenarios"), (missions.resolve(), dest)]
    plan: list[tuple[Path, str]] = []
    in_the_way: list[Path] = []
    for src, rel, kind in _sources():
        target = dest / rel
        text = src.read_text("utf-8")
        if kind != "schema":
            text = _rewrite(text, src.resolve(), target, dest, roots)
        if target.is_dir() or (target.exists() and not target.is_file()):
            raise ExamplesError(f"{target} is in the way (not a regular file)",
                                hint="remove it, or copy into another folder")
        try:
            is_file = target.is_file()
        except OSError as exc:  # a parent that is a file, a name too long, ...
            raise ExamplesError(f"cannot write {target}: {exc.strerror or exc}",
                                hint="choose a folder you can write to") from None
        if is_file:
            try:
                same = target.read_text("utf-8") == text
            except (OSError, UnicodeDecodeError):
                same = False
            if same:
                continue
            if not force:
                in_the_way.append(target)
                continue
        plan.append((target, text))
    if in_the_way:
        more = f" and {len(in_the_way) - 1} more" if len(in_the_way) > 1 else ""
        raise ExamplesError(f"{in_the_way[0]}{more} already exist with other content",
                            hint="--force overwrites them, or copy into another folder")
    written: list[Path] = []
    for target, text in plan:
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise ExamplesError(f"cannot write {target}: {exc.strerror or exc}",
                                hint="choose a folder you can write to") from None
        written.append(target)
    return written
