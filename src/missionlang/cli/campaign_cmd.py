"""``missionlang campaign MISSION``: many seeded trials of a mission, measured like Table I.

A thin shell over :mod:`missionlang.campaign`: checks every input before a trial runs (the
mission and ``--compare`` compile, the numbers, ``--set``, ``--until``, the world, that
``--report`` and ``--json`` can be written), then runs the trials in local worker processes or
on a dask cluster with a progress bar on stderr, prints the Markdown table on stdout and
writes the report. Bad input is one line ``missionlang campaign: WHAT (hint: HOW)`` and exit
1, before anything runs; a report that cannot be written after the run is saved to a temporary
file instead, so no run is lost. Exit 0 when the campaign ran (whatever the missions'
outcomes), 1 on bad input, a failed write or a trial that broke (outcome ``error``), 130 on
Ctrl-C (the finished trials are still reported). The compiler, adapters, campaign package and
matplotlib are imported inside the command; no campaign logic lives here.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from missionlang import ir
    from missionlang.campaign.metrics import MetricConfig

EXIT_INTERRUPTED = 130
_DEFAULT_UNTIL = "300 s"


class _Bad(Exception):
    def __init__(self, message: str, hint: str = ""):
        super().__init__(message)
        self.message = message
        self.hint = hint


def _say(message: str, hint: str = "") -> None:
    typer.echo(f"missionlang campaign: {message}" + (f" (hint: {hint})" if hint else ""),
               err=True)


def _int(text: str, option: str, *, minimum: int | None) -> int:
    try:
        value = int(text.strip())
    except ValueError:
        raise _Bad(f"{option} must be a whole number, got '{text}'",
                   f"e.g. {option} {max(minimum or 0, 1) * 10}") from None
    if minimum is not None and value < minimum:
        raise _Bad(f"{option} must be at least {minimum}, got {value}",
                   f"e.g. {option} {max(minimum, 1) * 10}")
    return value


def _sets(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise _Bad(f"--set expects NAME=VALUE, got '{item}'", "e.g. --set hover_time=2s")
        out[name.strip()] = value.strip()
    return out


def _until(text: str) -> float:
    from missionlang.units import Dim, UnitError, convert

    try:
        value = convert(text, Dim(s=1))
    except UnitError as exc:
        raise _Bad(f"--until '{text}' is not a duration: {exc.message}",
                   "e.g. --until '300 s'") from None
    if not math.isfinite(value) or value <= 0:
        raise _Bad(f"--until must be a positive duration, got '{text}'", "e.g. --until '300 s'")
    return value


def _probe(folder: Path, option: str) -> None:
    """Write and remove a file in ``folder``: the only sure test that it is writable."""
    try:
        fd, name = tempfile.mkstemp(prefix=".missionlang-probe-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise _Bad(f"{option}: cannot write in {folder}: {exc.strerror or exc}",
                   "choose a folder you can write to") from None


def _check_report(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise _Bad(f"--report {folder} is a file, not a folder",
                   "give a folder; it is created if missing")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _Bad(f"--report: cannot create {folder}: {exc.strerror or exc}",
                   "choose a folder you can write to") from None
    _probe(folder, "--report")


def _check_json(path: Path) -> None:
    if path.is_dir():
        raise _Bad(f"--json {path} is a folder", "give a file name, e.g. --json campaign.json")
    parent = path.parent
    if not parent.is_dir():
        raise _Bad(f"--json: no such folder: {parent}", "create it first, or pick another path")
    if path.exists() and not os.access(path, os.W_OK):
        raise _Bad(f"--json: cannot write {path}: permission denied",
                   "choose a file you can write")
    _probe(parent, "--json")


def _compile(path: Path, overrides: dict[str, str], option: str) -> ir.Mission:
    from missionlang.compiler import compile_file
    from missionlang.diagnostics import Severity, render_text
    from missionlang.loader import path_problem

    if (problem := path_problem(path)) is not None:
        said = f"no such mission file: {path}" if problem.startswith("no such file") \
            else f"the mission: {problem}"
        raise _Bad(said + (f" ({option})" if option else ""),
                   "give the path of a mission .yaml, e.g. missions/hover_land.yaml")
    result = compile_file(path, overrides=overrides)
    errors = [d for d in result.diagnostics if d.severity is Severity.ERROR]
    if not result.ok or result.mission is None:
        typer.echo(render_text(result.diagnostics), err=True)
        raise _Bad(f"{path} has {len(errors)} problem{'s' * (len(errors) != 1)}",
                   f"run 'missionlang validate {path}'")
    return result.mission


def _check_states(mission: ir.Mission, config: MetricConfig, given: dict[str, bool]) -> None:
    from missionlang.diagnostics import suggestion_hint

    names = sorted({part for name in mission.states for part in name.split(".")})
    for option, state in (("--pick-start", config.pick_start),
                          ("--pick-done", config.pick_done),
                          ("--place-done", config.place_done)):
        if given[option] and state not in names:
            raise _Bad(f"{option} '{state}': {mission.file} has no such state",
                       suggestion_hint(state, names, "states"))


def _check_world(mission: ir.Mission, world: Path | None, seed: int) -> None:
    """Build the adapter once with the first seed: a bad world fails here, not per trial."""
    from missionlang.adapters import AdapterError, adapters
    from missionlang.campaign.trials import DEFAULT_ADAPTER

    if world is None and mission.world is not None and mission.adapter == DEFAULT_ADAPTER:
        world = Path(mission.world)
    try:
        adapter = adapters().get(DEFAULT_ADAPTER)(seed=seed, world=world,
                                                  rate_hz=mission.rate_hz)
    except AdapterError as exc:
        raise _Bad(exc.message, exc.hint or "check the world file with 'missionlang validate'"
                   ) from None
    adapter.close()


def register(app: typer.Typer) -> None:
    @app.command("campaign")
    def campaign(
        mission_path: Annotated[Path, typer.Argument(metavar="MISSION",
                                                     help="The mission file to run.")],
        trials: Annotated[str, typer.Option("--trials", "-n", metavar="N",
                                            help="Number of trials (at least 1).")] = "10",
        seed: Annotated[str, typer.Option(
            "--seed", metavar="S", help="Trial i runs with seed S+i.")] = "0",
        workers: Annotated[str, typer.Option(
            "--workers", "-w", metavar="W",
            help="Worker processes on this machine (results do not depend on it).")] = "1",
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
        world: Annotated[Path | None, typer.Option(
            "--world", metavar="FILE",
            help="World file (default: the mission's, else the sim's default).")] = None,
        until: Annotated[str, typer.Option(
            "--until", metavar="DURATION", help="Sim-time limit of each trial.")
        ] = _DEFAULT_UNTIL,
        report: Annotated[Path | None, typer.Option(
            "--report", metavar="DIR",
            help="Write report.md, campaign.json, pick_times.png and rates.png here.")
        ] = None,
        json_path: Annotated[Path | None, typer.Option(
            "--json", metavar="FILE", help="Write the JSON report to FILE.")] = None,
        compare: Annotated[Path | None, typer.Option(
            "--compare", metavar="OTHER_MISSION",
            help="Run the same seeds through a second mission and report the difference.")
        ] = None,
        dask: Annotated[str | None, typer.Option(
            "--dask", metavar="ADDRESS",
            help="Run the trials on this dask.distributed scheduler (the 'dask' extra).")
        ] = None,
        pick_start: Annotated[str | None, typer.Option(
            "--pick-start", metavar="STATE",
            help="State whose entry starts a pick (default pre_pick).")] = None,
        pick_done: Annotated[str | None, typer.Option(
            "--pick-done", metavar="STATE",
            help="State whose entry marks a pick done (default reaching_post_pick_waypoint)."
        )] = None,
        place_done: Annotated[str | None, typer.Option(
            "--place-done", metavar="STATE",
            help="State whose entry marks a package placed (default "
                 "reaching_post_place_waypoint).")] = None,
        quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                            help="No progress bar and no table on stdout.")
                         ] = False,
    ) -> None:
        """Run a mission over many seeds on the sim and report Table I's statistics."""
        try:
            code = _campaign(mission_path, trials, seed, workers, sets or [], world, until,
                             report, json_path, compare, dask,
                             {"pick_start": pick_start, "pick_done": pick_done,
                              "place_done": place_done}, quiet)
        except _Bad as exc:
            _say(exc.message, exc.hint)
            code = 1
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            code = EXIT_INTERRUPTED
        raise typer.Exit(code)


def _campaign(mission_path: Path, trials_text: str, seed_text: str, workers_text: str,
              set_items: list[str], world: Path | None, until_text: str, report: Path | None,
              json_path: Path | None, compare_path: Path | None, dask: str | None,
              states: dict[str, str | None], quiet: bool) -> int:
    from missionlang.campaign.metrics import MetricConfig
    from missionlang.campaign.trials import CampaignError

    # Every check first: a campaign may run for minutes, and a typo must not cost them.
    trials = _int(trials_text, "--trials", minimum=1)
    seed = _int(seed_text, "--seed", minimum=None)
    workers = _int(workers_text, "--workers", minimum=1)
    overrides = _sets(set_items)
    until_s = _until(until_text)
    from missionlang.loader import path_problem

    if world is not None and (problem := path_problem(world)) is not None:
        said = f"no such file: {world}" if problem.startswith("no such file") else problem
        raise _Bad(f"--world: {said}", "see missions/worlds/")
    default = MetricConfig()
    config = MetricConfig(pick_start=states["pick_start"] or default.pick_start,
                          pick_done=states["pick_done"] or default.pick_done,
                          place_done=states["place_done"] or default.place_done)
    given = {f"--{k.replace('_', '-')}": v is not None for k, v in states.items()}
    mission = _compile(mission_path, overrides, "")
    _check_states(mission, config, given)
    other = None
    if compare_path is not None:
        other = _compile(compare_path, overrides, "--compare")
        _check_states(other, config, given)
    if report is not None:
        _check_report(report)
    if json_path is not None:
        _check_json(json_path)
    if dask is not None:
        import importlib.util

        if importlib.util.find_spec("dask") is None or \
                importlib.util.find_spec("dask.distributed") is None:
            raise _Bad("--dask needs dask.distributed, which is not installed",
                       "pip install 'missionlang[dask]'")
    _check_world(mission, world, seed)

    try:
        result = _run_one(mission_path, trials, seed, workers, overrides, world, until_s,
                          config, dask, quiet)
        other_result = None
        if compare_path is not None and not result["interrupted"]:
            other_result = _run_one(compare_path, trials, seed, workers, overrides, world,
                                    until_s, config, dask, quiet)
    except CampaignError as exc:
        raise _Bad(exc.message, exc.hint) from None
    return _write(result, other_result, report, json_path, quiet)


def _run_one(mission_path: Path, trials: int, seed: int, workers: int,
             overrides: dict[str, str], world: Path | None, until_s: float,
             config: MetricConfig, dask: str | None, quiet: bool) -> dict[str, Any]:
    from missionlang.campaign.report import campaign_result
    from missionlang.campaign.trials import (
        CampaignInterrupted,
        Progress,
        make_specs,
        run_dask,
        run_local,
    )

    specs = make_specs(mission_path, trials=trials, seed=seed, overrides=overrides,
                       world=world, until_s=until_s, config=config)
    progress = Progress(trials, sys.stderr, label=mission_path.name, enabled=not quiet)
    started = time.perf_counter()
    interrupted = False
    try:
        if dask is not None:
            records = run_dask(specs, dask, progress.update)
        else:
            records = run_local(specs, workers, progress.update)
    except CampaignInterrupted as exc:
        records, interrupted = exc.records, True
    finally:
        progress.close()
    return campaign_result(
        mission=str(mission_path), records=records, seed=seed,
        workers=workers if dask is None else 0,
        executor=f"dask at {dask}" if dask is not None else "local processes",
        wall_time_s=time.perf_counter() - started, config=config.to_json(),
        until_s=until_s, world=None if world is None else str(world), overrides=overrides,
        requested=trials, interrupted=interrupted)


def _write(result: dict[str, Any], other: dict[str, Any] | None, report: Path | None,
           json_path: Path | None, quiet: bool) -> int:
    from missionlang.campaign.report import markdown, to_json, write_plots, write_report

    code = 0
    text = markdown(result, other)
    if not quiet:
        # With a report folder the per-trial tables go there; stdout gets the summary.
        typer.echo(text.split("\n## Trials of ")[0].rstrip() if report is not None else text)
    if report is not None:
        try:
            written = write_report(report, result, other, plots=False)
        except OSError as exc:
            _say(f"--report: cannot write in {report}: {exc.strerror or exc}",
                 f"the JSON report is saved in {_rescue(to_json(result, other))}")
            written, code = [], 1
        if written:
            try:
                written += write_plots(report, result, other)
            except Exception as exc:  # a plotting bug must not cost the campaign its report
                _say(f"--report: the plots failed: {type(exc).__name__}: {exc}",
                     f"report.md and campaign.json are written in {report}")
                code = 1
            if not quiet:
                typer.echo(f"report: {', '.join(str(p) for p in written)}")
    if json_path is not None:
        doc = to_json(result, other)
        try:
            json_path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
            if not quiet:
                typer.echo(f"json: {json_path}")
        except OSError as exc:
            _say(f"--json: cannot write {json_path}: {exc.strerror or exc}",
                 f"the JSON report is saved in {_rescue(doc)}")
            code = 1
    broken = [r for res in (result, other) if res is not None for r in res["records"]
              if r.get("error")]
    if broken:
        first = broken[0]
        _say(f"{len(broken)} trial{'s' * (len(broken) != 1)} broke; the first, seed "
             f"{first['seed']}: {first['error']}",
             "rerun it with 'missionlang run MISSION --seed N' (MISSIONLANG_DEBUG=1 for the "
             "traceback)")
        code = code or 1
    if result["interrupted"]:
        return EXIT_INTERRUPTED
    return code


def _rescue(doc: dict[str, Any]) -> str:
    fd, name = tempfile.mkstemp(prefix="missionlang-campaign-", suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(json.dumps(doc, indent=2) + "\n")
    return name
