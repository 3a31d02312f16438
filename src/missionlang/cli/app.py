"""The ``missionlang`` command: builds the typer app from one module per command."""

from __future__ import annotations

from typing import Annotated

import typer

from missionlang import __version__
from missionlang.cli import (  # one module per command
    behaviors_cmd,
    campaign_cmd,
    graph_cmd,
    lint_cmd,
    run_cmd,
    schema_cmd,
    test_cmd,
    validate_cmd,
)

app = typer.Typer(
    name="missionlang",
    help="A mission language for aerial manipulators: validate, lint, draw and run missions.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"missionlang {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """missionlang command line."""


validate_cmd.register(app)
lint_cmd.register(app)
schema_cmd.register(app)
run_cmd.register(app)
behaviors_cmd.register(app)
test_cmd.register(app)
campaign_cmd.register(app)
graph_cmd.register(app)


INTERNAL_ERROR = 3


def main() -> None:
    """Entry point: usage errors exit 2, mission problems 1, and a bug in missionlang itself
    prints one line (the traceback only with MISSIONLANG_DEBUG=1) and exits 3."""
    import os
    import sys

    try:
        app()
    except Exception as exc:  # the last line of defence: no traceback for users
        if os.environ.get("MISSIONLANG_DEBUG"):
            raise
        print(f"missionlang: internal error: {type(exc).__name__}: {exc} "
              "(set MISSIONLANG_DEBUG=1 for the traceback; please report it)", file=sys.stderr)
        sys.exit(INTERNAL_ERROR)


if __name__ == "__main__":  # python -m missionlang.cli.app (python -m missionlang is the same)
    main()
