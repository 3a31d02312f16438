"""``missionlang graph MISSION [--format dot|mermaid|svg|png] [-o FILE] [--run RUNLOG] [--set]``:
draw a mission's state machine (docs/graph.md).

A thin shell over :mod:`missionlang.graph`: compiles the mission (its problems are printed to
stderr exactly as ``missionlang validate`` prints them, exit 1), reads the ``--run`` log, writes
the text or the image. ``dot`` and ``mermaid`` go to stdout unless ``-o`` names a file; ``svg``
and ``png`` go to ``-o FILE`` (``-o -`` for stdout), by default to the mission's name with the
format's suffix next to the mission file. Without ``--format`` the format comes from the suffix
of ``-o`` (``.dot``/``.gv``, ``.mmd``/``.mermaid``, ``.svg``, ``.png``), else ``dot``. Every
problem is one line on stderr and exit code 1. The compiler and the graph module are imported
inside the command, so other commands do not pay for them.
"""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from missionlang.cli.common import parse_sets


class Format(str, Enum):
    dot = "dot"
    mermaid = "mermaid"
    svg = "svg"
    png = "png"


SUFFIX_FORMATS = {".dot": Format.dot, ".gv": Format.dot, ".mmd": Format.mermaid,
                  ".mermaid": Format.mermaid, ".svg": Format.svg, ".png": Format.png}
STDOUT = Path("-")


def _fail(message: str) -> typer.Exit:
    typer.echo(f"missionlang graph: {message}", err=True)
    return typer.Exit(1)


def register(app: typer.Typer) -> None:
    @app.command("graph")
    def graph(
        mission_path: Annotated[Path, typer.Argument(
            metavar="MISSION", help="The mission file to draw.")],
        fmt: Annotated[Format | None, typer.Option(
            "--format", "-f", help="dot, mermaid (text), svg or png (through graphviz's dot); "
                                   "default: from the -o suffix, else dot.")] = None,
        output: Annotated[Path | None, typer.Option(
            "--output", "-o", metavar="FILE",
            help="Write here ('-' for stdout). Default: stdout for dot and mermaid, "
                 "MISSION-NAME.svg/.png next to the mission file for svg and png.")] = None,
        run: Annotated[Path | None, typer.Option(
            "--run", metavar="RUNLOG", help="Overlay a run log (missionlang run --log): visit "
                                            "counts, edges taken, recovery edges never taken.")
        ] = None,
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
    ) -> None:
        """Draw the mission's state machine: composite states as clusters, user events green,
        recovery edges red, interrupts in a legend box, guards and timeouts on the edges."""
        from missionlang import graph as g
        from missionlang.compiler import compile_file
        from missionlang.diagnostics import Severity, render_text
        from missionlang.runlog import RunLogError, read_log

        overrides = parse_sets(sets or [])
        if fmt is None:
            fmt = SUFFIX_FORMATS.get(output.suffix.lower(), Format.dot) if output else Format.dot
        from missionlang.loader import path_problem

        if (problem := path_problem(mission_path)) is not None:
            raise _fail(problem)
        if run is not None and (problem := path_problem(run)) is not None:
            missing = problem.startswith("no such file")
            raise _fail(f"no such run log: {run}" if missing else f"the run log: {problem}")
        if output is not None and output != STDOUT and not output.parent.is_dir():
            raise _fail(f"no such folder: {output.parent} (for -o {output})")

        result = compile_file(mission_path, overrides=overrides)
        if result.diagnostics:
            typer.echo(render_text(result.diagnostics), err=True)
        errors = sum(1 for d in result.diagnostics if d.severity is Severity.ERROR)
        if not result.ok or result.mission is None:
            raise _fail(f"{errors} problem{'s' * (errors != 1)} in {mission_path}: "
                        "no graph drawn")
        mission = result.mission

        overlay = None
        if run is not None:
            try:
                overlay = g.overlay_from_log(mission, read_log(run))
            except (RunLogError, g.GraphError) as exc:
                raise _fail(str(exc)) from None

        if fmt is Format.mermaid:
            data = g.to_mermaid(mission, overlay).encode("utf-8")
        else:
            text = g.to_dot(mission, overlay)
            if fmt is Format.dot:
                data = text.encode("utf-8")
            else:
                try:
                    data = g.render_with_dot(text, fmt.value)
                except g.GraphError as exc:
                    raise _fail(str(exc)) from None

        if output is None and fmt in (Format.svg, Format.png):
            output = mission_path.parent / f"{mission.name}.{fmt.value}"
        if output is None or output == STDOUT:
            sys.stdout.flush()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
            return
        try:
            output.write_bytes(data)
        except OSError as exc:
            raise _fail(f"cannot write {output}: {exc.strerror}") from None
        typer.echo(f"wrote {output}", err=True)

