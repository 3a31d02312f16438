"""The campaign's metrics, defined in this one place: picks, pick times, placements,
end-to-end success and tracking errors of one trial, as pure functions of the run.

Input: the run's transitions (``RunSummary.transitions``: ``{t, from, to, trigger,
recovery}``, in order), the sampled signal tables of its ticks (:class:`Sample`, taken by the
trial's ``on_tick``), its outcome and the number of packages in its world. Output:
:class:`TrialMetrics`. Nothing here runs a mission, so every definition is unit-tested on
synthetic transitions and signals (tests/test_campaign.py).

Definitions (docs/campaigns.md repeats them):

* A state is **entered** at a transition whose ``to`` path (the qualified name split at dots)
  contains it and whose ``from`` path does not; a move between its children is no entry.
* A **package's pick** starts at the first entry of ``pick_start`` (default ``pre_pick``)
  after the previous package's pick ended, and **succeeds** at the next entry of ``pick_done``
  (default ``reaching_post_pick_waypoint``). Entries of ``pick_start`` in between are retries
  of the same package (``attempts`` counts them all). A pick still open when the run ends
  failed. Its **pick time** runs from that first ``pick_start`` entry to the ``pick_done``
  entry, retries included.
* **Pick success rate** = picked packages / packages whose pick started, over all trials.
  With recovery a package counts as picked however many retries it took (the paper's "90 %
  with recovery"); a mission without recovery edges ends its attempt at the first failure,
  so the same definition gives the "80 % without".
* A package is **placed** at an entry of ``place_done`` (default
  ``reaching_post_place_waypoint``) that follows a successful pick not yet placed.
* **End-to-end success**: the run reached a ``final: success`` state (outcome ``success``) and
  placed every package of its world; for a mission without a ``pick_start`` state the
  packages are not asked for (``packages=None``) and success alone counts. Where the platform
  knows the ground truth (``Adapter.task_truth``: the sim), it must agree — every package
  resting on its slot, the sensor stuck on the wall; a success it does not confirm is a
  **false success**, reported and not counted.
* **Tracking errors** (mean absolute error while flying): over the sampled ticks whose
  innermost state runs a flight behavior (:data:`FLIGHT_BEHAVIORS`; the trial resolves them to
  state names), from the first source that a flying tick publishes, in this order:
  ``flight.error`` (the behaviors' own ``flight.error.x|z|yaw|speed``), ``flight.reference``
  (|``flight.reference.x|z|yaw`` - ``pose.*``|, the velocity error as the norm of
  ``flight.reference.velocity.*`` - ``velocity.*``), ``tracking.error`` (the adapter's
  setpoint distance: a norm only, so x, z and yaw stay unknown; a ``tracking.error`` that is
  exactly 0 on every flying tick counts as not published: it is the sim's value while its own
  position loop is idle, i.e. whenever the behaviors fly ``rpyt``), else ``none``. The source
  is reported beside the numbers. Yaw differences are wrapped to [-pi, pi].

Imports only the standard library.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from missionlang.adapters.base import truth_agrees

__all__ = [
    "ERROR_SIGNALS",
    "FLIGHT_BEHAVIORS",
    "REFERENCE_SIGNALS",
    "SAMPLED_SIGNALS",
    "TRACKING_SOURCES",
    "MetricConfig",
    "PackagePick",
    "Sample",
    "Tracking",
    "TrialMetrics",
    "entries",
    "placements",
    "package_picks",
    "tracking_errors",
    "trial_metrics",
]

#: Behaviors that fly a reference with the flight controllers: their states are "flying".
FLIGHT_BEHAVIORS: tuple[str, ...] = (
    "takeoff", "hover", "goto", "waypoints", "land", "visual_servo", "poke_grasp", "place",
    "retreat", "press", "check_adhesion", "track_roi",
)

#: The behaviors' own tracking errors (reference minus measurement), SI: what the campaign
#: reads first.
ERROR_SIGNALS: Mapping[str, str] = {
    "x": "flight.error.x", "z": "flight.error.z", "yaw": "flight.error.yaw",
    "velocity": "flight.error.speed",
}
#: The behaviors' reference, read when no error signal is published.
REFERENCE_SIGNALS: Mapping[str, str] = {
    "x": "flight.reference.x", "z": "flight.reference.z", "yaw": "flight.reference.yaw",
    "velocity.x": "flight.reference.velocity.x", "velocity.y": "flight.reference.velocity.y",
    "velocity.z": "flight.reference.velocity.z",
}
_MEASURED = {"x": "pose.x", "z": "pose.z", "yaw": "pose.yaw", "velocity.x": "velocity.x",
             "velocity.y": "velocity.y", "velocity.z": "velocity.z"}
#: Every signal a trial samples per tick (the rest of the table is not kept).
SAMPLED_SIGNALS: tuple[str, ...] = (*ERROR_SIGNALS.values(), *REFERENCE_SIGNALS.values(),
                                    *_MEASURED.values(), "tracking.error")
#: The sources of the tracking errors, best first.
TRACKING_SOURCES = ("flight.error", "flight.reference", "tracking.error", "none")


@dataclass(frozen=True)
class MetricConfig:
    """Which states mark a pick and a placement (defaults: missions/pick_place.yaml), and
    which behaviors count as flying."""

    pick_start: str = "pre_pick"
    pick_done: str = "reaching_post_pick_waypoint"
    place_done: str = "reaching_post_place_waypoint"
    flight_behaviors: tuple[str, ...] = FLIGHT_BEHAVIORS

    def to_json(self) -> dict[str, Any]:
        return {**asdict(self), "flight_behaviors": list(self.flight_behaviors)}


@dataclass(frozen=True)
class Sample:
    """One tick: mission time, innermost active state, the sampled signals."""

    t: float
    state: str
    signals: Mapping[str, Any]


@dataclass(frozen=True)
class PackagePick:
    """One package's pick: first ``pick_start`` entry, entries in all, the ``pick_done``
    entry (``None``: it failed)."""

    start_s: float
    attempts: int
    done_s: float | None = None

    @property
    def picked(self) -> bool:
        return self.done_s is not None

    @property
    def time_s(self) -> float | None:
        return None if self.done_s is None else self.done_s - self.start_s


@dataclass(frozen=True)
class Tracking:
    """Mean absolute tracking errors over the flying ticks, and where they came from. A value
    is ``None`` when its source did not publish it."""

    source: str = "none"
    ticks: int = 0
    x_m: float | None = None
    z_m: float | None = None
    yaw_rad: float | None = None
    velocity_m_s: float | None = None
    norm_m: float | None = None
    counts: Mapping[str, int] = field(default_factory=dict)  # ticks behind each value


@dataclass(frozen=True)
class TrialMetrics:
    outcome: str
    picks: tuple[PackagePick, ...]
    placed: int
    packages: int | None
    end_to_end: bool
    tracking: Tracking
    #: The mission said success and the platform's ground truth says the task is not done.
    false_success: bool = False
    truth: Mapping[str, Any] = field(default_factory=dict)

    @property
    def picked(self) -> int:
        return sum(p.picked for p in self.picks)

    @property
    def attempted(self) -> int:
        return len(self.picks)

    def to_json(self) -> dict[str, Any]:
        tr = self.tracking
        return {
            "outcome": self.outcome,
            "packages": self.packages,
            "packages_attempted": self.attempted,
            "packages_picked": self.picked,
            "packages_placed": self.placed,
            "end_to_end": self.end_to_end,
            "false_success": self.false_success,
            "truth": dict(self.truth),
            "picks": [{"start_s": p.start_s, "attempts": p.attempts, "picked": p.picked,
                       "time_s": p.time_s} for p in self.picks],
            "tracking": {"source": tr.source, "ticks": tr.ticks, "x_m": tr.x_m,
                         "z_m": tr.z_m, "yaw_rad": tr.yaw_rad,
                         "velocity_m_s": tr.velocity_m_s, "norm_m": tr.norm_m,
                         "counts": dict(tr.counts)},
        }


def _path(name: Any) -> tuple[str, ...]:
    return tuple(str(name).split(".")) if name else ()


def entries(transitions: Iterable[Mapping[str, Any]], state: str) -> list[float]:
    """The times ``state`` was entered (see the module docstring)."""
    return [float(tr["t"]) for tr in transitions if _enters(tr, state)]


def _enters(tr: Mapping[str, Any], state: str) -> bool:
    return state in _path(tr.get("to")) and state not in _path(tr.get("from"))


def package_picks(transitions: Sequence[Mapping[str, Any]], config: MetricConfig
                  ) -> tuple[PackagePick, ...]:
    """One :class:`PackagePick` per package whose pick started."""
    out: list[PackagePick] = []
    start: float | None = None
    attempts = 0
    for tr in transitions:
        if _enters(tr, config.pick_start):
            if start is None:
                start, attempts = float(tr["t"]), 0
            attempts += 1
        if _enters(tr, config.pick_done) and start is not None:
            out.append(PackagePick(start, attempts, float(tr["t"])))
            start = None
    if start is not None:
        out.append(PackagePick(start, attempts))
    return tuple(out)


def placements(transitions: Sequence[Mapping[str, Any]], config: MetricConfig) -> int:
    """Packages placed: ``place_done`` entries, each after a successful pick not yet placed."""
    held = placed = 0
    picking = False
    for tr in transitions:
        if _enters(tr, config.pick_start):
            picking = True
        if _enters(tr, config.pick_done) and picking:  # the same rule as package_picks
            picking = False
            held += 1
        if _enters(tr, config.place_done) and held > 0:
            held -= 1
            placed += 1
    return placed


def _number(signals: Mapping[str, Any], name: str) -> float | None:
    value = signals.get(name)
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def _source(flying: Sequence[Sample]) -> str:
    for source, key in (("flight.error", ERROR_SIGNALS["x"]),
                        ("flight.reference", REFERENCE_SIGNALS["x"])):
        if any(_number(s.signals, key) is not None for s in flying):
            return source
    if any(_number(s.signals, "tracking.error") not in (None, 0.0) for s in flying):
        return "tracking.error"
    return "none"


def tracking_errors(samples: Iterable[Sample], flying_states: Iterable[str] | None
                    ) -> Tracking:
    """Mean absolute tracking errors over the samples whose state is in ``flying_states``
    (``None``: every sample)."""
    states = None if flying_states is None else frozenset(flying_states)
    flying = [s for s in samples if states is None or s.state in states]
    source = _source(flying)
    sums: dict[str, float] = {}
    counts: dict[str, int] = {}

    def add(axis: str, value: float | None) -> None:
        if value is not None:
            sums[axis] = sums.get(axis, 0.0) + abs(value)
            counts[axis] = counts.get(axis, 0) + 1

    for s in flying:
        sig = s.signals
        if source == "flight.error":
            for axis, name in ERROR_SIGNALS.items():
                value = _number(sig, name)
                add(axis, _wrap(value) if axis == "yaw" and value is not None else value)
        elif source == "flight.reference":
            for axis in ("x", "z", "yaw"):
                ref, meas = _number(sig, REFERENCE_SIGNALS[axis]), _number(sig, _MEASURED[axis])
                if ref is not None and meas is not None:
                    add(axis, _wrap(ref - meas) if axis == "yaw" else ref - meas)
            parts = []
            for axis in ("velocity.x", "velocity.y", "velocity.z"):
                ref, meas = _number(sig, REFERENCE_SIGNALS[axis]), _number(sig, _MEASURED[axis])
                if ref is not None and meas is not None:
                    parts.append(ref - meas)
            if parts:
                add("velocity", math.sqrt(sum(p * p for p in parts)))
        elif source == "tracking.error":
            add("norm", _number(sig, "tracking.error"))

    def mean(axis: str) -> float | None:
        return sums[axis] / counts[axis] if counts.get(axis) else None

    return Tracking(source=source, ticks=len(flying), x_m=mean("x"), z_m=mean("z"),
                    yaw_rad=mean("yaw"), velocity_m_s=mean("velocity"), norm_m=mean("norm"),
                    counts=dict(counts))


def trial_metrics(transitions: Sequence[Mapping[str, Any]], samples: Iterable[Sample], *,
                  outcome: str, config: MetricConfig = MetricConfig(),
                  packages: int | None = None,
                  flying_states: Iterable[str] | None = None,
                  truth: Mapping[str, Any] | None = None) -> TrialMetrics:
    """Every metric of one trial. ``packages``: how many the world holds (``None``: the
    mission picks none, end-to-end is the outcome alone); ``flying_states``: the states whose
    ticks count for the tracking errors (``None``: all); ``truth``: the platform's ground
    truth at the end (a success it does not confirm is a *false success*: not end-to-end)."""
    picks = package_picks(transitions, config)
    placed = placements(transitions, config)
    reported = outcome == "success" and (packages is None or placed >= packages)
    false_success = outcome == "success" and not truth_agrees(truth)
    return TrialMetrics(outcome=outcome, picks=picks, placed=placed, packages=packages,
                        end_to_end=reported and not false_success,
                        tracking=tracking_errors(samples, flying_states),
                        false_success=false_success, truth=dict(truth or {}))
