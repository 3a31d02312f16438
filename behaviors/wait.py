"""``wait``: hold still (command nothing) for a duration, then finish with ``done``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    params_object,
    quantity_param,
)


class Wait(Behavior):
    name = "wait"
    summary = "Do nothing for 'duration', then finish with 'done' (settling, operator pauses)."
    params_schema = params_object(
        {"duration": quantity_param("s", "How long to wait", minimum=0.0, default=1.0)}
    )
    success_outcomes = ("done",)
    failure_outcomes = ()
    can_block = False

    def __init__(self) -> None:
        self._until_s = 0.0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self._until_s = t + float(params["duration"])

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult("done" if t >= self._until_s else Status.RUNNING)
