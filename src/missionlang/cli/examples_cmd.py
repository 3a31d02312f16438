"""``missionlang examples [--list] [DIR] [--force]``: copy the shipped missions into a folder."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

DEFAULT_DIR = Path("missionlang-examples")


def register(app: typer.Typer) -> None:
    @app.command("examples")
    def examples(
        folder: Annotated[Path, typer.Argument(
            help="Where to copy them (created if needed).", show_default=True)] = DEFAULT_DIR,
        list_only: Annotated[bool, typer.Option(
            "--list", help="List the examples instead of copying them.")] = False,
        force: Annotated[bool, typer.Option(
            "--force", help="Overwrite files of the same name that differ.")] = False,
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing on success.")
                         ] = False,
    ) -> None:
        """Copy the example missions (with lib/ and worlds/), their scenario tests and the
        JSON Schemas into FOLDER, laid out so that `missionlang run FOLDER/pick_place.yaml`
        runs at once."""
        from missionlang.examples import ExamplesError, copy_examples, list_examples

        if list_only:
            items = list_examples()
            width = max(len(e.path) for e in items)
            for e in items:
                line = f"{e.path:<{width}}  {e.kind:<11}  {e.description}".rstrip()
                typer.echo(line)
            raise typer.Exit(0)
        try:
            written = copy_examples(folder, force=force)
        except ExamplesError as exc:
            typer.echo(f"missionlang examples: {exc}", err=True)
            if exc.hint:
                typer.echo(f"    hint: {exc.hint}", err=True)
            raise typer.Exit(1) from None
        if not quiet:
            total = len(list_examples())
            typer.echo(f"{len(written)} of {total} files written to {folder}"
                       f"{' (the others were already there)' if len(written) < total else ''}")
            typer.echo(f"next: missionlang run {folder / 'pick_place.yaml'}")
