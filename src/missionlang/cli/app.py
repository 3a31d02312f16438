"""The ``missionlang`` command: builds the typer app from one module per command."""

from __future__ import annotations

from typing import Annotated, Any

import typer
from typer.core import TyperGroup

from missionlang import __version__
from missionlang.cli import (  # one module per command
    behaviors_cmd,
    campaign_cmd,
    examples_cmd,
    graph_cmd,
    lint_cmd,
    run_cmd,
    schema_cmd,
    test_cmd,
    validate_cmd,
)

USAGE_ERROR = 1  # bad input on the command line is bad input like any other: exit 1


# typer may raise the exceptions of its own vendored copy of click (0.28 does), not click's:
# the usage error class is found as the base of typer.BadParameter, which holds either way.
_UsageError: type[Exception] = next(c for c in typer.BadParameter.__mro__
                                    if c.__name__ == "UsageError")


class _Group(TyperGroup):
    """The command group: a usage error (an unknown option, a missing file, a bad value) exits
    1, as a problem in a mission file does, instead of click's 2."""

    def make_context(self, info_name: str | None, args: list[str], parent: Any = None,
                     **extra: Any) -> Any:
        try:
            return super().make_context(info_name, args, parent, **extra)
        except _UsageError as exc:
            raise _as_bad_input(exc) from None
        except ValueError as exc:
            raise _nul_byte(exc) from None

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _UsageError as exc:
            raise _as_bad_input(exc) from None
        except ValueError as exc:
            raise _nul_byte(exc) from None


def _nul_byte(exc: ValueError) -> Exception:
    """A path argument with a NUL byte (which no file name can hold) is bad input, not a bug:
    click and the standard library raise ValueError('embedded null byte') for it."""
    if "null byte" not in str(exc):
        return exc
    bad = _UsageError("a path holds a NUL byte, which no file name can: check the argument")
    return _as_bad_input(bad)


def _as_bad_input(exc: Exception) -> Exception:
    exc.exit_code = USAGE_ERROR  # type: ignore[attr-defined]
    return exc


app = typer.Typer(
    cls=_Group,
    name="missionlang",
    help="A mission language for aerial manipulators: validate, lint, draw and run missions.",
    # bare `missionlang` prints the help and exits 0 (see _root); typer's shell completion:
    # `missionlang --install-completion` (bash, zsh, fish, PowerShell), docs/running.md
    invoke_without_command=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"missionlang {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """missionlang command line."""
    if ctx.invoked_subcommand is None:  # bare `missionlang`: the help is what was asked for
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


validate_cmd.register(app)
lint_cmd.register(app)
schema_cmd.register(app)
run_cmd.register(app)
behaviors_cmd.register(app)
test_cmd.register(app)
campaign_cmd.register(app)
graph_cmd.register(app)
examples_cmd.register(app)


INTERNAL_ERROR = 3


def main() -> None:
    """Entry point: bad input (a usage error or a problem in a mission) exits 1, and a bug in
    missionlang itself prints one line (the traceback only with MISSIONLANG_DEBUG=1) and exits 3."""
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
