"""Running a campaign's trials: one trial on the sim, many in local worker processes or on a
dask.distributed cluster, and the progress bar on stderr.

:func:`run_trial` is the one trial function every executor runs: it compiles the mission (once
per process), builds the adapter with the trial's seed (the world's distributions and its
random faults are drawn from it), runs the mission in simulated time up to ``until_s``,
samples the signals the metrics need on every flying tick, and returns a plain, picklable,
JSON-ready record (the metrics of :mod:`.metrics`). It never raises: a trial that breaks is a
record with outcome ``error`` and the message. A trial's result depends on its spec only, so
the records are the same for any number of workers, in any completion order
(tests/test_campaign.py checks W=1 against W=2 and dask).

:func:`run_local` runs the specs in this process (``workers == 1``) or in a
``ProcessPoolExecutor`` with the ``spawn`` start method (no fork of a process that holds
threads or pymunk spaces); the workers ignore SIGINT so Ctrl-C reaches the parent, which
cancels the trials not started and raises :class:`CampaignInterrupted` with the finished ones.
:func:`run_dask` maps the same function over a cluster (dask imported only there; the
``dask`` extra). Imports the compiler, adapters and runner inside the trial; must not import
the CLI.
"""

from __future__ import annotations

import math
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from missionlang.adapters.base import truth_for
from missionlang.campaign.metrics import SAMPLED_SIGNALS, MetricConfig, Sample, trial_metrics

if TYPE_CHECKING:
    from missionlang import ir

__all__ = [
    "DEFAULT_ADAPTER",
    "DEFAULT_UNTIL_S",
    "CampaignError",
    "CampaignInterrupted",
    "Progress",
    "TrialSpec",
    "flying_states",
    "is_pick_mission",
    "make_specs",
    "run_dask",
    "run_local",
    "run_trial",
]

DEFAULT_UNTIL_S = 300.0
DEFAULT_ADAPTER = "sim"
_DASK_SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")


class CampaignError(Exception):
    """Bad input or an unreachable cluster: one line, and a hint."""

    def __init__(self, message: str, hint: str = ""):
        super().__init__(message)
        self.message = message
        self.hint = hint


class CampaignInterrupted(Exception):
    """Ctrl-C: the records of the trials that finished."""

    def __init__(self, records: list[dict[str, Any]]):
        super().__init__(f"interrupted after {len(records)} trials")
        self.records = records


@dataclass(frozen=True)
class TrialSpec:
    """Everything one trial depends on (picklable: sent to the workers)."""

    index: int
    seed: int
    mission: str  # absolute path
    overrides: tuple[tuple[str, str], ...] = ()
    world: str | None = None  # absolute path; None: the mission's own, else the default
    until_s: float = DEFAULT_UNTIL_S
    config: MetricConfig = field(default_factory=MetricConfig)
    adapter: str = DEFAULT_ADAPTER


def make_specs(mission: str | Path, *, trials: int, seed: int,
               overrides: Mapping[str, str] | None = None, world: str | Path | None = None,
               until_s: float = DEFAULT_UNTIL_S, config: MetricConfig | None = None
               ) -> list[TrialSpec]:
    """Trial i runs with seed ``seed + i``."""
    over = tuple(sorted((overrides or {}).items()))
    return [TrialSpec(index=i, seed=seed + i, mission=str(Path(mission).resolve()),
                      overrides=over, world=None if world is None else str(Path(world).resolve()),
                      until_s=until_s, config=config or MetricConfig())
            for i in range(trials)]


def is_pick_mission(mission: ir.Mission, config: MetricConfig) -> bool:
    """Whether the mission has a ``pick_start`` state (then its world's packages count)."""
    return any(config.pick_start in name.split(".") for name in mission.states)


def _truth(mission: ir.Mission, adapter: Any, picks: bool) -> dict[str, Any]:
    """The ground truth that judges the mission's task: its behaviors' (truth_for), and the
    packages whenever the campaign counts it as a pick mission (by its states' names)."""
    truth = adapter.task_truth()
    out = truth_for({s.behavior for s in mission.states.values() if s.behavior is not None},
                    truth)
    if picks:
        out.update({k: truth[k] for k in ("packages", "packages_on_slots") if k in truth})
    return out


def flying_states(mission: ir.Mission, config: MetricConfig) -> frozenset[str]:
    """The states whose behavior is one of ``config.flight_behaviors``."""
    return frozenset(name for name, st in mission.states.items()
                     if st.behavior in config.flight_behaviors)


_Stamp = tuple[tuple[str, int, int], ...]
_COMPILED: dict[tuple[str, tuple[tuple[str, str], ...]], tuple[ir.Mission, _Stamp]] = {}


def _stamp(files: Iterable[str]) -> _Stamp:
    out = []
    for f in files:
        try:
            st = Path(f).stat()
            out.append((f, st.st_mtime_ns, st.st_size))
        except OSError:
            out.append((f, -1, -1))
    return tuple(out)


def _compiled(path: str, overrides: tuple[tuple[str, str], ...]) -> ir.Mission:
    """The compiled mission, once per process (a dask worker lives on between campaigns, so
    an edit of any of the mission's files compiles it again)."""
    key = (path, overrides)
    cached = _COMPILED.get(key)
    if cached is not None and _stamp(cached[0].files) == cached[1]:
        return cached[0]
    from missionlang.compiler import compile_file

    result = compile_file(path, overrides=dict(overrides))
    if not result.ok or result.mission is None:
        first = result.diagnostics[0].message if result.diagnostics else "?"
        raise CampaignError(f"{path} does not compile: {first}")
    _COMPILED[key] = (result.mission, _stamp(result.mission.files))
    return result.mission


def run_trial(spec: TrialSpec) -> dict[str, Any]:
    """Run one trial; its record (never raises)."""
    started = time.perf_counter()
    record: dict[str, Any] = {"index": spec.index, "seed": spec.seed}
    try:
        record.update(_trial(spec))
    except Exception as exc:  # a broken trial is a result, not the end of the campaign
        record.update({
            "outcome": "error", "final_state": "", "reason": "", "sim_time_s": 0.0,
            "ticks": 0, "faults": 0, "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(),
            "metrics": trial_metrics([], [], outcome="error", config=spec.config).to_json(),
        })
    record["wall_time_s"] = time.perf_counter() - started
    return record


def _trial(spec: TrialSpec) -> dict[str, Any]:
    from missionlang.adapters import adapters, mission_world
    from missionlang.runner import run_mission

    mission = _compiled(spec.mission, spec.overrides)
    config = spec.config
    adapter_cls = adapters().get(spec.adapter)
    world = Path(spec.world) if spec.world is not None else mission_world(
        mission.world, mission.adapter, spec.adapter, adapter_cls)
    adapter = adapter_cls(seed=spec.seed, world=world, rate_hz=mission.rate_hz,
                          events=list(mission.events))
    packages: int | None = None
    if is_pick_mission(mission, config):
        model = getattr(adapter, "world_model", None)
        packages = len(model.packages) if model is not None else None
    flying = flying_states(mission, config)
    samples: list[Sample] = []

    def on_tick(t: float, state: str, signals: Mapping[str, Any]) -> None:
        if state in flying:
            samples.append(Sample(t, state, {k: signals[k] for k in SAMPLED_SIGNALS
                                             if k in signals}))

    summary = run_mission(mission, adapter, seed=spec.seed, until_s=spec.until_s,
                          telemetry_hz=0.0, on_tick=on_tick)
    metrics = trial_metrics(summary.transitions, samples, outcome=summary.outcome.value,
                            config=config, packages=packages, flying_states=flying,
                            truth=_truth(mission, adapter, packages is not None))
    return {"outcome": summary.outcome.value, "final_state": summary.final_state,
            "reason": summary.reason, "sim_time_s": summary.sim_time_s,
            "ticks": summary.ticks, "faults": len(summary.faults), "error": None,
            "metrics": metrics.to_json(),
            "chance_faults": dict(adapter.chance_faults()),
            "fired": [str(t.get("transition", "")) for t in summary.transitions]}


# ---------------------------------------------------------------------- progress
class Progress:
    """A progress bar on ``stream``: one line rewritten with ``\\r`` on a terminal, else one
    plain line per tenth of the trials (and the last)."""

    def __init__(self, total: int, stream: TextIO | None = None, *, label: str = "trials",
                 width: int = 30, enabled: bool = True):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.label = label
        self.width = width
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.done = 0
        self.ok = 0
        self._decile = 0
        self._start = time.perf_counter()

    def update(self, record: Mapping[str, Any]) -> None:
        self.done += 1
        self.ok += bool(record.get("metrics", {}).get("end_to_end"))
        if not self.enabled:
            return
        if self.tty:
            self.stream.write("\r\x1b[K" + self.line())
            self.stream.flush()
            return
        decile = self.done * 10 // max(self.total, 1)
        if decile > self._decile or self.done == self.total:
            self._decile = decile
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def line(self) -> str:
        filled = self.done * self.width // max(self.total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        return (f"{self.label} [{bar}] {self.done}/{self.total}  end-to-end ok {self.ok}  "
                f"{time.perf_counter() - self._start:.1f} s")

    def close(self) -> None:
        if self.enabled and self.tty and self.done:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------- executors
def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_local(specs: Sequence[TrialSpec], workers: int,
              on_record: Callable[[dict[str, Any]], None] | None = None
              ) -> list[dict[str, Any]]:
    """The records of ``specs``, in spec order, run in ``workers`` processes."""
    done: list[dict[str, Any]] = []

    def finish(record: dict[str, Any]) -> None:
        done.append(record)
        if on_record is not None:
            on_record(record)

    if workers <= 1:
        try:
            for spec in specs:
                record = run_trial(spec)
                if record["outcome"] == "interrupted":  # the runner took the Ctrl-C
                    raise KeyboardInterrupt
                finish(record)
        except KeyboardInterrupt:
            raise CampaignInterrupted(_ordered(done)) from None
        return _ordered(done)
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(specs)) or 1, mp_context=context,
                               initializer=_ignore_sigint)
    try:
        pending: set[Future[dict[str, Any]]] = {pool.submit(run_trial, s) for s in specs}
        while pending:
            ready, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in ready:
                finish(future.result())
    except KeyboardInterrupt:  # the finally clause cancels the trials not started
        raise CampaignInterrupted(_ordered(done)) from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return _ordered(done)


def run_dask(specs: Sequence[TrialSpec], address: str,
             on_record: Callable[[dict[str, Any]], None] | None = None,
             *, timeout_s: float = 10.0) -> list[dict[str, Any]]:
    """The records of ``specs`` run on the dask.distributed scheduler at ``address``. Its
    workers need missionlang installed and the mission's files at the same paths."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise CampaignError("--dask needs dask.distributed, which is not installed",
                            "pip install 'missionlang[dask]'") from None
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in _DASK_SCHEMES:
        raise CampaignError(f"--dask {address}: unknown address scheme '{scheme}'",
                            "give the scheduler's address, e.g. tcp://HOST:8786")
    try:
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except Exception as exc:  # OSError, TimeoutError, ValueError for a malformed address
        raise CampaignError(f"cannot reach the dask scheduler at {address}: "
                            f"{type(exc).__name__}: {exc}",
                            "start one with 'dask scheduler' and workers with 'dask worker "
                            "ADDRESS', or give its address as tcp://HOST:8786") from None
    done: list[dict[str, Any]] = []
    try:
        futures = client.map(run_trial, list(specs), pure=False)
        try:
            with client.as_current():  # as_completed looks for the current client
                for future in as_completed(futures):
                    record = future.result()
                    done.append(record)
                    if on_record is not None:
                        on_record(record)
        except KeyboardInterrupt:
            client.cancel(futures)
            raise CampaignInterrupted(_ordered(done)) from None
    finally:
        client.close()
    return _ordered(done)


def _ordered(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    return sorted(records, key=lambda r: int(r["index"]))


def finite_or_none(value: float | None) -> float | None:
    """JSON has no NaN: ``None`` for a missing or non-finite number."""
    return value if value is not None and math.isfinite(value) else None
