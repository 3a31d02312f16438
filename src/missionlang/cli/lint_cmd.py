"""``missionlang lint PATH... [--strict] [--format text|json|github|sarif]``: the mission
linter's findings (docs/lint-rules.md). A mission that does not compile is reported as
``validate`` reports it; world and scenario files are skipped. Exit 1 when there is an error (with
``--strict``, a warning too)."""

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
    sarif = "sarif"


def register(app: typer.Typer) -> None:
    @app.command("lint")
    def lint(
        paths: Annotated[list[Path], typer.Argument(help="Mission files, or folders of them.")],
        strict: Annotated[bool, typer.Option(
            "--strict", help="Treat warnings as errors (exit 1).")] = False,
        fmt: Annotated[Format, typer.Option("--format", "-f", help="Output format.")
                       ] = Format.text,
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print findings only.")
                         ] = False,
    ) -> None:
        """Check that each mission's recovery story is complete: reachability, ways out,
        handled failures, timeouts, bounded retries, shadowed edges, unused names."""
        from dataclasses import replace

        from missionlang import __version__
        from missionlang.compiler import compile_file
        from missionlang.diagnostics import Severity, render_github, render_json, render_text
        from missionlang.lint import lint_mission, render_sarif, suppressed
        overrides = parse_sets(sets or [])
        files = [f for f in yaml_files(existing_paths(paths)) if file_kind(f) == "mission"]
        findings = []
        for f in files:
            result = compile_file(f, overrides=overrides)
            findings.extend(result.diagnostics)
            if result.mission is not None:
                findings.extend(suppressed(lint_mission(result.mission)))
        if strict:
            findings = [replace(d, severity=Severity.ERROR) if d.severity is Severity.WARNING
                        else d for d in findings]
        errors = sum(d.severity is Severity.ERROR for d in findings)
        warnings = sum(d.severity is Severity.WARNING for d in findings)
        if fmt is Format.json:
            typer.echo(render_json(findings))
        elif fmt is Format.sarif:
            typer.echo(render_sarif(findings, __version__))
        elif fmt is Format.github:
            if findings:
                typer.echo(render_github(findings))
        else:
            if findings:
                typer.echo(render_text(findings))
            if not quiet:
                n = len(files)
                if findings:
                    typer.echo(f"{errors} error{'s' * (errors != 1)}, {warnings} "
                               f"warning{'s' * (warnings != 1)} in {n} file{'s' * (n != 1)}")
                else:
                    typer.echo(f"ok: {n} file{'s' * (n != 1)} lint clean")
        raise typer.Exit(1 if errors else 0)
