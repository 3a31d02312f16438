"""Helpers the command modules share: finding YAML files, telling their kinds, reading --set."""

from __future__ import annotations

from pathlib import Path

import typer

YAML_SUFFIXES = (".yaml", ".yml")


def existing_paths(paths: list[Path]) -> list[Path]:
    """The paths, or a usage error (exit code 1) naming the first that cannot be read: missing,
    a NUL byte, a symlink loop, a device or a FIFO (folders are fine)."""
    from missionlang.loader import path_problem

    for p in paths:
        problem = path_problem(p, folder_ok=True)
        if problem is not None:
            raise typer.BadParameter(problem, param_hint="PATHS")
    return paths


def yaml_files(paths: list[Path]) -> list[Path]:
    """Files as given, and the YAML files under each folder (sorted, recursively); a usage
    error when there are none."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            out.extend(sorted(f for f in p.rglob("*") if f.suffix in YAML_SUFFIXES
                              and f.is_file()))
        else:
            out.append(p)
    if not out:
        raise typer.BadParameter("no .yaml files found", param_hint="PATHS")
    return out


def file_kind(path: Path) -> str:
    """'world' for a simulation world (a top-level ``world`` key and no ``missionlang``),
    'scenario' for a scenario test (a top-level ``scenario`` key and no ``missionlang``),
    'mission' for everything else (a file that does not load is reported as a mission)."""
    from missionlang.loader import load_file
    from missionlang.sim.world import is_world_data

    loaded = load_file(path)
    if not loaded.ok:
        return "mission"
    if is_world_data(loaded.data):
        return "world"
    data = loaded.data
    if isinstance(data, dict) and "scenario" in data and "missionlang" not in data:
        return "scenario"
    return "mission"


def parse_sets(items: list[str]) -> dict[str, str]:
    """``--set NAME=VALUE`` options as a mapping (a usage error when one has no '=')."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise typer.BadParameter(f"expected NAME=VALUE, got '{item}'", param_hint="--set")
        out[name.strip()] = value.strip()
    return out
