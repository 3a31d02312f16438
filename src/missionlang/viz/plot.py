"""Plots of a run's signals: the x-z path coloured by state, the state timeline, the
contact-force estimate and the thrust-gain estimate (the paper's Fig. 4 and Fig. 3).

Owns :class:`PlotRecorder`, the runner's ``on_tick`` callback that keeps, per tick, the time,
the innermost active state and the signals the panels need (:data:`PLOTTED_SIGNALS`), with
:meth:`PlotRecorder.figure`, which draws the four panels, and :meth:`PlotRecorder.write`,
which saves them as a PNG. Any adapter will do: a
panel whose signals were never published says so instead of plotting.

Imports the standard library at module level and matplotlib (the Agg canvas, never pyplot)
inside :meth:`PlotRecorder.figure` only. Must not import the interpreter, the runner, the CLI
or cv2.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["PLOTTED_SIGNALS", "PlotRecorder"]

_PATH = ("pose.x", "pose.z")
_FORCE = ("estimator.contact_force.x", "estimator.contact_force.z", "estimator.contact_force")
_GAIN = ("estimator.thrust_gain",)
PLOTTED_SIGNALS: tuple[str, ...] = _PATH + _FORCE + _GAIN

_MIN_PATH_SPAN_M = 0.5  # a hover's path is shown at least this wide, not zoomed into its noise


def _number(value: Any) -> float:
    """A signal value as a float; NaN for a value that is not a number."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return math.nan


class PlotRecorder:
    """Collects ``(t, state, PLOTTED_SIGNALS)`` at every tick (call it as ``on_tick``)."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.states: list[str] = []
        self.values: dict[str, list[float]] = {name: [] for name in PLOTTED_SIGNALS}
        self.published: set[str] = set()  # the signals seen at least once

    def __call__(self, t: float, state: str, signals: Mapping[str, Any]) -> None:
        self.times.append(float(t))
        self.states.append(state)
        for name, column in self.values.items():
            if name in signals:
                self.published.add(name)
            column.append(_number(signals.get(name)))

    def runs(self) -> list[tuple[str, int, int]]:
        """The state's runs: ``(state, first index, index after the last)``, in time order."""
        out: list[tuple[str, int, int]] = []
        for i, state in enumerate(self.states):
            if out and out[-1][0] == state:
                out[-1] = (state, out[-1][1], i + 1)
            else:
                out.append((state, i, i + 1))
        return out

    def write(self, path: Path, *, title: str = "") -> None:
        """Draw the four panels into the PNG ``path`` (``OSError`` when it cannot be
        written)."""
        self.figure(title=title).savefig(path, format="png")

    def figure(self, *, title: str = "") -> Figure:
        """The four panels as a matplotlib figure on the Agg canvas: the path (left), the
        state timeline, the contact force and the thrust gain (right, one time axis)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        order = list(dict.fromkeys(self.states))  # states in order of first appearance
        palette = _palette(len(order))
        colours = {state: palette[i] for i, state in enumerate(order)}
        timeline_in = 0.6 + 0.22 * max(1, len(order))
        fig = Figure(figsize=(13.0, max(7.5, 5.0 + timeline_in)), dpi=100,
                     layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25),
                                height_ratios=(timeline_in, 2.2, 2.2))
        path_ax = fig.add_subplot(grid[:, 0])
        timeline_ax = fig.add_subplot(grid[0, 1])
        force_ax = fig.add_subplot(grid[1, 1], sharex=timeline_ax)
        gain_ax = fig.add_subplot(grid[2, 1], sharex=timeline_ax)
        self._path(path_ax, colours)
        self._timeline(timeline_ax, order, colours)
        self._series(force_ax, _FORCE, ("x", "z", "|F|"), "contact force estimate [N]")
        self._series(gain_ax, _GAIN, ("k_t",), "thrust gain estimate [m/s²]")
        gain_ax.set_xlabel("mission time [s]")
        if title:
            fig.suptitle(title, fontsize=13)
        return fig

    # ------------------------------------------------------------------ panels
    def _missing(self, ax: Axes, names: Sequence[str]) -> bool:
        """Whether none of ``names`` was published; the panel then says so."""
        if any(name in self.published for name in names):
            return False
        text = "not published" if self.times else "no ticks recorded"
        ax.text(0.5, 0.5, f"{text}\n({', '.join(names)})", transform=ax.transAxes,
                ha="center", va="center", color="0.4")
        return True

    def _path(self, ax: Axes, colours: Mapping[str, Any]) -> None:
        ax.set_title("path (x-z), coloured by state")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        if self._missing(ax, _PATH):
            ax.set_xticks([])
            ax.set_yticks([])
            return
        xs, zs = self.values["pose.x"], self.values["pose.z"]
        shown: set[str] = set()
        for state, start, stop in self.runs():
            end = min(stop + 1, len(xs))  # on to the next run's first point: no gaps
            ax.plot(xs[start:end], zs[start:end], color=colours[state], linewidth=2,
                    label=None if state in shown else state)
            shown.add(state)
        ax.plot(xs[0], zs[0], "o", color="black", markersize=6, label="start")
        ax.plot(xs[-1], zs[-1], "x", color="black", markersize=8, markeredgewidth=2,
                label="end")
        finite = [(x, z) for x, z in zip(xs, zs, strict=True)
                  if math.isfinite(x) and math.isfinite(z)]
        if finite:  # at least _MIN_PATH_SPAN_M each way around the path's middle
            cx = (min(x for x, _ in finite) + max(x for x, _ in finite)) / 2
            cz = (min(z for _, z in finite) + max(z for _, z in finite)) / 2
            half = _MIN_PATH_SPAN_M / 2
            ax.update_datalim([(cx - half, cz - half), (cx + half, cz + half)])
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=9,
                  frameon=False)

    def _timeline(self, ax: Axes, order: Sequence[str], colours: Mapping[str, Any]) -> None:
        ax.set_title("state timeline", loc="left")
        if not self.times:
            self._missing(ax, ("state",))
            return
        rows = {state: i for i, state in enumerate(order)}
        runs = self.runs()
        last_step = self.times[-1] - self.times[-2] if len(self.times) > 1 else 0.0
        for k, (state, start, _) in enumerate(runs):
            begin = self.times[start]
            # A run lasts until the next one begins; the last, one tick past its last tick.
            end = self.times[runs[k + 1][1]] if k + 1 < len(runs) \
                else self.times[-1] + last_step
            ax.broken_barh([(begin, max(end - begin, last_step))], (rows[state] - 0.4, 0.8),
                           facecolors=colours[state])
        ax.set_yticks(range(len(order)), labels=list(order), fontsize=9)
        ax.set_ylim(len(order) - 0.5, -0.5)  # the first state on top
        ax.grid(True, axis="x", alpha=0.3)
        ax.tick_params(labelbottom=False)

    def _series(self, ax: Axes, names: Sequence[str], labels: Sequence[str], title: str
                ) -> None:
        ax.set_title(title, loc="left")
        if self._missing(ax, names):
            ax.set_yticks([])
            return
        shown = [(name, label) for name, label in zip(names, labels, strict=True)
                 if name in self.published]
        for name, label in shown:
            # The magnitude, thin and dashed in black, lets a component under it show.
            style: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.0} \
                if name == "estimator.contact_force" else {"linewidth": 1.4}
            ax.plot(self.times, self.values[name], label=label, **style)
        ax.grid(True, alpha=0.3)
        if len(shown) > 1:  # above the panel, right of its left-aligned title: off the data
            ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=len(shown),
                      fontsize=9, frameon=False, borderaxespad=0.2)


def _palette(n: int) -> list[Any]:
    """``n`` distinct colours: tab10, or tab20 for more states (repeating past 20)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    size = 10 if n <= 10 else 20
    return [cmap(i % size) for i in range(n)]
