"""``missionlang validate PATH...``: check mission files and report every problem."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer


class Format(str, Enum):
    text = "text"
    json = "json"
    github = "github"


MISSION_SUFFIXES = (".yaml", ".yml")


def mission_files(paths: list[Path]) -> list[Path]:
    """Files as given, and the YAML files under each folder (sorted, recursively)."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            out.extend(sorted(f for f in p.rglob("*") if f.suffix in MISSION_SUFFIXES
                              and f.is_file()))
        else:
            out.append(p)
    return out


def parse_sets(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise typer.BadParameter(f"expected NAME=VALUE, got '{item}'", param_hint="--set")
        out[name.strip()] = value.strip()
    return out


def register(app: typer.Typer) -> None:
    @app.command("validate")
    def validate(
        paths: Annotated[list[Path], typer.Argument(help="Mission files or folders of them.")],
        fmt: Annotated[Format, typer.Option("--format", "-f", help="Output format.")
                       ] = Format.text,
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print problems only.")
                         ] = False,
    ) -> None:
        """Check mission files: YAML, schema, behaviors, params, guards, references."""
        from missionlang.compiler import compile_file
        from missionlang.diagnostics import Severity, render_github, render_json, render_text

        missing = [p for p in paths if not p.exists()]
        if missing:
            raise typer.BadParameter(f"no such file or folder: {missing[0]}",
                                     param_hint="PATHS")
        overrides = parse_sets(sets or [])
        files = mission_files(paths)
        if not files:
            raise typer.BadParameter("no .yaml files found", param_hint="PATHS")
        diagnostics = []
        bad_files = 0
        for f in files:
            result = compile_file(f, overrides=overrides)
            diagnostics.extend(result.diagnostics)
            if not result.ok:
                bad_files += 1
        errors = sum(1 for d in diagnostics if d.severity is Severity.ERROR)
        if fmt is Format.json:
            typer.echo(render_json(diagnostics))
        elif fmt is Format.github:
            if diagnostics:
                typer.echo(render_github(diagnostics))
        else:
            if diagnostics:
                typer.echo(render_text(diagnostics))
            if not quiet:
                if errors:
                    typer.echo(f"{errors} problem{'s' * (errors != 1)} in {bad_files} of "
                               f"{len(files)} file{'s' * (len(files) != 1)}")
                else:
                    typer.echo(f"ok: {len(files)} file{'s' * (len(files) != 1)} valid")
        raise typer.Exit(1 if errors else 0)
