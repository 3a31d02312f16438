"""``missionlang run MISSION``: compile a mission and run it on an adapter.

A thin shell over :func:`missionlang.runner.run_mission`: parses the options, prints the
mission's problems exactly as ``missionlang validate`` does, picks the adapter, shows a status
line and the end report, writes ``--summary-json``, and exits 0 when the mission ends in a
``final: success`` state, 1 when it fails or times out (or the input is bad), 2 on a usage
error and 130 on Ctrl-C. ``--video`` and ``--plot`` hand the runner the recorders of
:mod:`missionlang.viz` as its ``on_tick`` callback; their files are checked before the run and
written after it. The compiler, adapters, runner and viz (cv2, matplotlib) are imported inside
the command, so other commands do not pay for them; no run logic lives here.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TextIO

import typer

from missionlang.cli.common import parse_sets

if TYPE_CHECKING:
    from missionlang.runner import RunSummary

EXIT_INTERRUPTED = 130
_SHOWN_TRANSITIONS = 25
_SHOWN_FAULTS = 10


def _quantity(text: str, what: str, option: str, unit: str, *, positive: bool) -> float:
    from missionlang.units import Dim, UnitError, convert

    dim = Dim(s=1) if unit == "s" else Dim(s=-1)
    try:
        value = convert(text, dim)
    except UnitError as exc:
        raise typer.BadParameter(f"'{text}' is not {what}: {exc}", param_hint=option) from None
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        raise typer.BadParameter(f"'{text}': {what} must be "
                                 f"{'positive' if positive else 'zero or more'}",
                                 param_hint=option)
    return value


#: A mission's bool param of this name says whether it raises its own events (pick, place,
#: ...); --events and --interactive set it to false unless --set gives it.
AUTONOMOUS_PARAM = "autonomous"


def _warn(message: str) -> None:
    typer.echo(f"missionlang run: warning: {message}", err=True)


def _fail(message: str) -> int:
    """Print one error line and give the exit code of bad input."""
    typer.echo(f"missionlang run: {message}", err=True)
    return 1


def _unwritable(option: str, path: Path, suffixes: tuple[str, ...]) -> str | None:
    """Why ``path`` cannot take ``option``'s output (wrong suffix, missing folder, no write
    permission), or None. Probes by opening the file for appending, so nothing of an
    existing file is lost and a new one is removed again."""
    if path.suffix.lower() not in suffixes:
        shown = f"'{path.suffix}'" if path.suffix else "no suffix"
        return (f"{option}: cannot write a file with {shown}; name it "
                + " or ".join(suffixes))
    if path.is_dir():
        return f"{option}: {path} is a folder; give a file name"
    if not path.parent.is_dir():
        return f"{option}: no such folder: {path.parent}"
    existed = path.exists()
    try:
        with path.open("ab"):
            pass
    except OSError as exc:
        return f"{option}: cannot write {path}: {exc.strerror}"
    if not existed:
        path.unlink()
    return None


def _fan_out(callbacks: list[Callable[[float, str, Mapping[str, Any]], None]]
             ) -> Callable[[float, str, Mapping[str, Any]], None] | None:
    """One ``on_tick`` calling each recorder in turn (None without any)."""
    if not callbacks:
        return None

    def on_tick(t: float, state: str, signals: Mapping[str, Any]) -> None:
        for callback in callbacks:
            callback(t, state, signals)

    return on_tick


class StatusLine:
    """One line on stderr, rewritten in place at most ten times a second of wall time; where
    stderr is not a terminal (a pipe, a file), one plain line per state change instead."""

    def __init__(self, stream: TextIO, *, interval_s: float = 0.1):
        self.stream = stream
        self.interval_s = interval_s
        self.tty = stream.isatty()
        self._next = 0.0
        self._shown = False
        self._state = ""

    def __call__(self, t: float, state: str) -> None:
        if not self.tty:
            if state != self._state:
                self._state = state
                self.stream.write(f"  t = {t:9.2f} s   {state}\n")
                self.stream.flush()
            return
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self.interval_s
        self.stream.write(f"\r\x1b[K  t = {t:9.2f} s   {state}")
        self.stream.flush()
        self._shown = True

    def clear(self) -> None:
        if self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


def report(summary: RunSummary, log: Path | None) -> str:
    """The end report: outcome, final state, times, transitions, unhandled events, faults."""
    lines = [f"{summary.outcome.value}: {summary.reason}",
             f"  final state   {summary.final_state or '-'}",
             f"  sim time      {summary.sim_time_s:.3f} s in {summary.ticks} ticks "
             f"(wall {summary.wall_time_s:.2f} s"
             + (f", {summary.overruns} overrun{'s' * (summary.overruns != 1)}"
                if summary.overruns else "") + ")",
             f"  transitions   {len(summary.transitions)}"]
    for tr in summary.transitions[:_SHOWN_TRANSITIONS]:
        mark = "  (recovery)" if tr["recovery"] else ""
        lines.append(f"    {tr['t']:9.3f} s  {tr['from']} -> {tr['to']}  [{tr['trigger']}]{mark}")
    if len(summary.transitions) > _SHOWN_TRANSITIONS:
        lines.append(f"    ... {len(summary.transitions) - _SHOWN_TRANSITIONS} more"
                     + (" in the log" if log else " (write them with --log FILE)"))
    if summary.unhandled_events:
        shown = ", ".join(f"{u['event']} at {u['t']:g} s" for u in summary.unhandled_events[:10])
        more = len(summary.unhandled_events) - 10
        lines.append(f"  unhandled     {shown}" + (f" (+{more} more)" if more > 0 else ""))
    lr = summary.last_resort
    if lr is not None:
        lines.append(f"  last resort   {lr['result']} at {lr['ended_s']:.3f} s (from "
                     f"{lr['started_s']:.3f} s, after the run ended by {lr['cause']}"
                     + (f"; {lr['description']}" if lr.get("description") else "") + ")")
    lines.append(f"  faults        {len(summary.faults) or 'none'}")
    for f in summary.faults[:_SHOWN_FAULTS]:
        lines.append(f"    {f['t']:9.3f} s  {f['state'] or '-'} [{f['where']}]: {f['message']}")
    if len(summary.faults) > _SHOWN_FAULTS:
        lines.append(f"    ... {len(summary.faults) - _SHOWN_FAULTS} more in the log")
    if log is not None:
        lines.append(f"  log           {log}")
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run(
        mission_path: Annotated[Path, typer.Argument(metavar="MISSION",
                                                     help="The mission file to run.")],
        adapter_name: Annotated[str | None, typer.Option(
            "--adapter", metavar="NAME",
            help="Platform adapter (default: the mission's 'adapter:' if installed, else "
                 "the default adapter).")] = None,
        world: Annotated[Path | None, typer.Option(
            "--world", metavar="FILE",
            help="World file for the adapter; for 'replay', the run log to play back.")
        ] = None,
        seed: Annotated[int, typer.Option("--seed", help="Seed for the adapter's randomness.")
                        ] = 0,
        sets: Annotated[list[str] | None, typer.Option(
            "--set", metavar="NAME=VALUE", help="Override a mission param (repeatable).")
        ] = None,
        events: Annotated[Path | None, typer.Option(
            "--events", metavar="FILE",
            help="Events script: a YAML list of {at: DURATION, event: NAME}.")] = None,
        interactive: Annotated[bool, typer.Option(
            "--interactive", help="Read event names from stdin while the mission runs "
                                  "(paces to the wall clock).")] = False,
        realtime: Annotated[bool, typer.Option(
            "--realtime", help="Pace ticks to the wall clock instead of running as fast as "
                               "possible.")] = False,
        until: Annotated[str | None, typer.Option(
            "--until", metavar="DURATION",
            help="Stop at this mission time (outcome 'timeout'), e.g. '30 s'.")] = None,
        log: Annotated[Path | None, typer.Option("--log", metavar="FILE",
                                                 help="Write the run log (JSON Lines).")
                       ] = None,
        summary_json: Annotated[Path | None, typer.Option(
            "--summary-json", metavar="FILE", help="Write the run summary as JSON.")] = None,
        telemetry_rate: Annotated[str, typer.Option(
            "--telemetry-rate", metavar="HZ",
            help="Telemetry records per second in the log (0: none).")] = "10 Hz",
        quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                            help="No status line and no end report.")
                         ] = False,
        video: Annotated[Path | None, typer.Option(
            "--video", metavar="FILE",
            help="Record the sim's scene (.mp4 or .avi), 30 frames per second of mission "
                 "time.")] = None,
        plot: Annotated[Path | None, typer.Option(
            "--plot", metavar="FILE",
            help="Plot the path, state timeline, contact force and thrust gain (.png).")
        ] = None,
    ) -> None:
        """Run a mission on an adapter (simulated time by default) and report how it ended."""
        try:
            code = _run(mission_path, adapter_name, world, seed, sets or [], events,
                        interactive, realtime, until, log, summary_json, telemetry_rate, quiet,
                        video, plot)
        except KeyboardInterrupt:  # before or after the loop, which handles its own
            typer.echo("interrupted", err=True)
            code = EXIT_INTERRUPTED
        raise typer.Exit(code)


def _run(mission_path: Path, adapter_name: str | None, world: Path | None, seed: int,
         sets: list[str], events: Path | None, interactive: bool, realtime: bool,
         until: str | None, log: Path | None, summary_json: Path | None, telemetry_rate: str,
         quiet: bool, video: Path | None, plot: Path | None) -> int:
    from missionlang.adapters import AdapterError, adapters, choose_adapter, mission_world
    from missionlang.compiler import compile_file
    from missionlang.diagnostics import Severity, render_text
    from missionlang.loader import path_problem
    from missionlang.registry import PluginLoadError, UnknownPlugin
    from missionlang.runner import InteractiveEvents, load_events, run_mission

    problem = path_problem(mission_path)
    if problem is not None:
        raise typer.BadParameter(problem, param_hint="MISSION")
    until_s = _quantity(until, "a duration", "--until", "s", positive=False) \
        if until is not None else None
    telemetry_hz = _quantity(telemetry_rate, "a rate", "--telemetry-rate", "Hz",
                             positive=False)
    for option, path in (("--events", events), ("--world", world)):
        if path is not None and (problem := path_problem(path)) is not None:
            raise typer.BadParameter(problem, param_hint=option)
    for option, path in (("--log", log), ("--summary-json", summary_json)):
        if path is not None and not path.parent.is_dir():
            raise typer.BadParameter(f"no such folder: {path.parent}", param_hint=option)
    if video is not None:
        from missionlang.viz.video import CODECS

        problem = _unwritable("--video", video, tuple(CODECS))
        if problem:
            return _fail(problem)
    if plot is not None:
        problem = _unwritable("--plot", plot, (".png",))
        if problem:
            return _fail(problem)
    overrides = parse_sets(sets)

    result = compile_file(mission_path, overrides=overrides)
    if (events is not None or interactive) and AUTONOMOUS_PARAM not in overrides \
            and result.mission is not None \
            and isinstance(getattr(result.mission.params.get(AUTONOMOUS_PARAM), "value", None),
                           bool):
        # Events from outside drive the mission: it stops raising its own (docs/running.md).
        overrides[AUTONOMOUS_PARAM] = "false"
        result = compile_file(mission_path, overrides=overrides)
        if not quiet:
            typer.echo(f"note: --{'events' if events is not None else 'interactive'} drives "
                       f"the mission, so its '{AUTONOMOUS_PARAM}' param is false", err=True)
    errors = [d for d in result.diagnostics if d.severity is Severity.ERROR]
    if not result.ok or result.mission is None:
        # Word for word what `missionlang validate MISSION` prints.
        typer.echo(render_text(result.diagnostics))
        typer.echo(f"{len(errors)} problem{'s' * (len(errors) != 1)} in 1 of 1 file")
        return 1
    if result.diagnostics:
        typer.echo(render_text(result.diagnostics), err=True)
    mission = result.mission
    declared = [e for e in mission.events]

    script = None
    if events is not None:
        script, problems = load_events(events, declared)
        if problems:
            typer.echo(render_text(problems), err=True)
        if any(d.severity is Severity.ERROR for d in problems):
            return 1

    name, note = choose_adapter(adapter_name, mission.adapter)
    if note:
        _warn(note)
    try:
        adapter_cls = adapters().get(name)
    except UnknownPlugin as exc:
        raise typer.BadParameter(exc.message + (f"; {exc.hint}" if exc.hint else ""),
                                 param_hint="--adapter") from None
    except PluginLoadError as exc:
        typer.echo(f"missionlang run: {exc.message}", err=True)
        if exc.hint:
            typer.echo(f"    hint: {exc.hint}", err=True)
        return 1
    if video is not None:
        from missionlang.viz.scene import capturable

        if not capturable(adapter_cls):
            return _fail(f"--video draws the sim adapter's scene, and adapter '{name}' has "
                         "none; run with --adapter sim (--plot works on any adapter)")
    # The mission's own world file is meant for the adapter the mission names (and one that
    # reads its worlds, as the kinematic double reads the sim's); --world goes to whichever
    # adapter runs.
    if world is None:
        world = mission_world(mission.world, mission.adapter, name, adapter_cls)
    try:
        adapter = adapter_cls(seed=seed, world=world, rate_hz=mission.rate_hz,
                              events=declared)
    except AdapterError as exc:
        typer.echo(f"missionlang run: {exc.message}", err=True)
        if exc.hint:
            typer.echo(f"    hint: {exc.hint}", err=True)
        return 1
    except Exception as exc:  # a third-party adapter's bug: named, no traceback
        typer.echo(f"missionlang run: adapter '{name}' failed to start: "
                   f"{type(exc).__name__}: {exc}", err=True)
        return 1
    if name == "replay" and script:
        _warn("the replay adapter already delivers the events recorded in the log; the "
              "events script adds to them")

    recorders: list[Callable[[float, str, Mapping[str, Any]], None]] = []
    recorder = plotter = None
    if video is not None:
        from missionlang.viz.video import VideoRecorder

        try:
            recorder = VideoRecorder(video, adapter)
        except OSError as exc:
            adapter.close()
            return _fail(f"--video: {exc}")
        recorders.append(recorder)
    if plot is not None:
        from missionlang.viz.plot import PlotRecorder

        plotter = PlotRecorder()
        recorders.append(plotter)

    source = None
    if interactive:
        source = InteractiveEvents(sys.stdin, declared=declared, warn=_warn).start()
        realtime = True  # typing an event into a mission running at 1000x is no use
        if not quiet:
            typer.echo(f"interactive: type an event and Enter ({', '.join(declared)})",
                       err=True)
    status = None
    if not quiet and (interactive or sys.stderr.isatty()):
        status = StatusLine(sys.stderr)
    try:
        summary = run_mission(mission, adapter, seed=seed, until_s=until_s,
                              events_script=script, log_path=log, realtime=realtime,
                              telemetry_hz=telemetry_hz, interactive_source=source,
                              status=status, on_tick=_fan_out(recorders))
    except OSError as exc:  # the log could not be created
        typer.echo(f"missionlang run: cannot write {exc.filename or log}: {exc.strerror}",
                   err=True)
        return 1
    finally:
        if status is not None:
            status.clear()
        if recorder is not None:
            recorder.close()
    code = summary.exit_code
    written: list[str] = []
    if recorder is not None:
        written.append(f"video: {video} ({recorder.frames} frame"
                       f"{'s' * (recorder.frames != 1)}, {recorder.duration_s:.1f} s)")
    if plotter is not None and plot is not None:
        try:
            plotter.write(plot, title=f"{mission.name} on {name}: {summary.outcome.value}")
            written.append(f"plot: {plot}")
        except OSError as exc:
            _fail(f"--plot: cannot write {plot}: {exc.strerror or exc}")
            code = code or 1
    failed_summary, failure = False, ""
    if summary_json is not None:
        data: dict[str, Any] = summary.to_json()
        try:
            summary_json.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        except OSError as exc:  # a full disk, a read-only folder: the report still comes
            failed_summary = True
            code = code or 1
            failure = f"--summary-json: cannot write {summary_json}: {exc.strerror or exc}"
    if not quiet:
        typer.echo(report(summary, log))
        for line in written:
            typer.echo(line)
    if failed_summary:
        _fail(failure)
    return code
