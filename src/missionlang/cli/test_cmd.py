"""``missionlang test SCENARIO...``: run scenario tests on the virtual clock."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from missionlang.cli.common import existing_paths, yaml_files


class Format(str, Enum):
    text = "text"
    json = "json"
    junit = "junit"


def register(app: typer.Typer) -> None:
    @app.command("test")
    def test(
        paths: Annotated[list[Path], typer.Argument(help="Scenario files or folders of them.")],
        fmt: Annotated[Format, typer.Option("--format", "-f", help="Output format.")
                       ] = Format.text,
        output: Annotated[Path | None, typer.Option("--output", "-o",
                                                    help="Write the report to a file.")
                          ] = None,
        coverage: Annotated[bool, typer.Option(
            "--coverage", help="Report which transitions the scenarios ran, per mission, "
                               "recovery edges first.")] = False,
    ) -> None:
        """Run scenario tests: a mission, injected events and signals, expectations."""
        import json

        from missionlang.adapters.base import AdapterError
        from missionlang.coverage import Coverage
        from missionlang.diagnostics import render_text
        from missionlang.scenario import junit_xml, load_scenario, result_json, run_scenario
        from missionlang.sim.world import is_world_file

        if output is not None and (output.is_dir() or not output.parent.is_dir()):
            # checked before the scenarios run, so a bad -o costs nothing
            what = "is a folder" if output.is_dir() else f"no such folder: {output.parent}"
            raise typer.BadParameter(f"cannot write {output}: {what}", param_hint="--output")
        # A folder of scenarios may keep the world files they use (worlds/): not scenarios.
        files = [f for f in yaml_files(existing_paths(paths)) if not is_world_file(f)]
        results = []
        covers: dict[str, Coverage] = {}
        bad = 0
        for f in files:
            scenario, problems = load_scenario(f)
            if scenario is None:
                bad += 1
                typer.echo(render_text(problems), err=True)
                continue
            try:
                results.append(run_scenario(scenario))
                if coverage:
                    key = scenario.mission.file
                    if key not in covers:
                        covers[key] = Coverage(scenario.mission)
                    covers[key].record(results[-1].fired)
            except AdapterError as exc:  # e.g. a fault the scenario's adapter cannot inject
                bad += 1
                hint = f"\n    hint: {exc.hint}" if exc.hint else ""
                typer.echo(f"{scenario.file}: error: {exc.message}{hint}", err=True)
        failed = sum(not r.passed for r in results)
        if fmt is Format.json:
            data: object = [result_json(r) for r in results]
            if coverage:
                data = {"scenarios": data, "coverage": [c.to_json() for c in covers.values()]}
            report = json.dumps(data, indent=2)
        elif fmt is Format.junit:
            report = junit_xml(results)
        else:
            lines = []
            for r in results:
                status = "PASS" if r.passed else "FAIL"
                lines.append(f"{status} {r.name} ({r.file}): {r.expectations} expectations, "
                             f"{r.outcome} in '{r.final_state}' at {r.sim_time_s:g} s sim, "
                             f"{r.wall_time_s * 1e3:.0f} ms")
                lines.extend(f"    {failure}" for failure in r.failures)
                lines.extend(f"    note: {note}" for note in r.notes)
            lines.append(f"{len(results) - failed} passed, {failed} failed"
                         + (f", {bad} could not be loaded" if bad else ""))
            lines.extend(c.text() for c in covers.values())
            report = "\n".join(lines)
        if output is not None:
            try:
                output.write_text(report + "\n", encoding="utf-8")
            except OSError as exc:  # a full disk, a folder gone meanwhile: keep the report
                typer.echo(report)
                typer.echo(f"missionlang test: cannot write {output}: {exc.strerror or exc}; "
                           "the report is above", err=True)
                raise typer.Exit(1) from None
        else:
            typer.echo(report)
        raise typer.Exit(1 if failed or bad else 0)
