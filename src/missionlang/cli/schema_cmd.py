"""``missionlang schema``: print the mission JSON Schema, optionally with behaviors' params."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    @app.command("schema")
    def schema(
        with_behaviors: Annotated[bool, typer.Option(
            "--with-behaviors",
            help="Compose each registered behavior's params schema into 'with:' blocks.")
        ] = False,
        output: Annotated[Path | None, typer.Option("--output", "-o", help="Write to a file.")
                          ] = None,
    ) -> None:
        """Print the mission JSON Schema (Draft 2020-12) for editors and CI."""
        import json

        from missionlang.registry import PluginLoadError, behaviors
        from missionlang.schema import compose_with_behaviors, mission_schema

        if with_behaviors:
            params = {}
            for name, cls in behaviors().load_all():
                if isinstance(cls, PluginLoadError):
                    typer.echo(f"warning: {cls.message}", err=True)
                    continue
                params[name] = dict(cls.params_schema)
            doc = compose_with_behaviors(params)
        else:
            doc = mission_schema()
        text = json.dumps(doc, indent=2) + "\n"
        if output is None:
            typer.echo(text, nl=False)
            return
        try:
            output.write_text(text, encoding="utf-8")
        except OSError as exc:
            typer.echo(f"missionlang schema: cannot write {output}: {exc.strerror or exc}",
                       err=True)
            typer.echo("    hint: give a file in a folder that exists and you can write to",
                       err=True)
            raise typer.Exit(1) from None
