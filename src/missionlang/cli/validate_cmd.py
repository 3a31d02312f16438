"""``missionlang validate PATH...``: check mission and world files and report every problem.

A YAML file whose top-level mapping has the key ``world`` and not ``missionlang`` is a
simulation world (missionlang.sim.world.is_world_data), one with the key ``scenario`` is a
scenario test (checked as ``missionlang test`` loads it, its mission included, without running
it); every other file is a mission.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from missionlang.cli.common import existing_paths, file_kind, parse_sets, yaml_files


class Format(str, Enum):
    text = "text"
    json = "json"
    github = "github"


def register(app: typer.Typer) -> None:
    @app.command("validate")
    def validate(
        paths: Annotated[list[Path], typer.Argument(
            help="Mission or world files, or folders of them.")],
        fmt: Annotated[Format, typer.Option("--format", "-f", help="Output format.")
                       ] = Format.text,
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print problems only.")
                         ] = False,
    ) -> None:
        """Check mission files (YAML, schema, behaviors, params, guards, references), world
        files (a top-level 'world' key: schema, units, ranges, distributions) and scenario
        files (a top-level 'scenario' key: schema, their mission, names, faults)."""
        from missionlang.compiler import compile_file
        from missionlang.diagnostics import Severity, render_github, render_json, render_text
        from missionlang.scenario import load_scenario
        from missionlang.sim.world import validate_world

        overrides = parse_sets(sets or [])
        files = yaml_files(existing_paths(paths))
        diagnostics = []
        bad_files = 0
        for f in files:
            kind = file_kind(f)
            if kind != "mission":
                problems = validate_world(f) if kind == "world" else load_scenario(f)[1]
                diagnostics.extend(problems)
                bad_files += bool(problems)
                continue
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
