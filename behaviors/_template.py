"""``template_hold``: a complete behavior to copy when writing a plugin (it holds, then ``done``).

Copy this file into your plugin package, rename the class and ``name``, and replace the body of
``start``/``step``. It is deliberately *not* registered as an entry point, so missions cannot
use it; register your copy in your package's ``pyproject.toml``:

    [project.entry-points."missionlang.behaviors"]
    my_hold = "my_package.my_hold:MyHold"

and check it in your tests with ``missionlang.testing.assert_behavior_conforms(MyHold)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    StopReason,
    params_object,
    quantity_param,
)
from missionlang.signals import SignalSpec, SignalType


class TemplateHold(Behavior):
    """Hold for ``duration``; end with ``disarmed`` if the motors disarm first."""

    # What a mission writes after `behavior:`; an identifier, unique among installed plugins.
    name = "template_hold"
    # One line: `missionlang behaviors` prints it in its table.
    summary = "Template for plugin authors: hold for 'duration', then finish with 'done'."

    # The `with:` block. params_object closes it (a misspelt param is a compile error) and
    # quantity_param lets a mission write "500 ms" or a bare SI number; start() always gets SI.
    # Bounds and bare-number defaults are in SI units too.
    params_schema = params_object({
        "duration": quantity_param("s", "How long to hold", default=0.5, minimum=0.0),
    })

    # Outcomes step() may return besides RUNNING. `error` is always possible (the interpreter
    # yields it when a behavior raises or returns garbage), so it is never declared. A failure
    # outcome that no transition handles sends the mission to its safe state.
    success_outcomes = ("done",)
    failure_outcomes = ("disarmed",)

    # Every signal step() reads, so the compiler and the linter know the dependency.
    reads = ("autopilot.armed",)
    # Signals this behavior adds to the table (guards may test them); values come back in
    # StepResult.signals, in the declared unit, under the behavior's own prefix.
    publishes = (
        SignalSpec("template_hold.remaining_s", SignalType.FLOAT, "s",
                   "time left before the hold is done", source="behavior:template_hold"),
    )
    # False: it always ends by itself, so a state running it needs no timeout edge.
    can_block = False

    def __init__(self) -> None:
        # No arguments: the interpreter creates one instance per state entry, and everything
        # a run needs arrives through start().
        self._until_s = 0.0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        # Time comes in as an argument; never read a clock, or runs stop being reproducible.
        self._until_s = t + float(params["duration"])

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        remaining_s = max(self._until_s - t, 0.0)
        published = {"template_hold.remaining_s": remaining_s}
        if not ctx.signals["autopilot.armed"]:
            return StepResult("disarmed", signals=published)
        if remaining_s <= 0.0:
            return StepResult("done", signals=published)
        # Commands go to the adapter; holding position means commanding nothing new. Values
        # must be finite numbers, bools, strings or lists of numbers, in SI units.
        return StepResult(Status.RUNNING, commands={}, signals=published)

    def stop(self, reason: StopReason) -> None:
        # Called on every exit, preemption included: release anything start() acquired here.
        self._until_s = 0.0
