"""The behavior contract: what a behavior plugin declares and the lifecycle it implements.

A behavior declares its name, the JSON Schema of its params (with units, ranges, defaults and a
doc line each), its success and failure outcomes (``error`` is always possible), the signals it
reads and the signals it publishes. At run time the interpreter calls ``start(ctx, params, t)``
once, ``step(ctx, t)`` every tick until it returns an outcome, and ``stop(reason)`` on every
exit, preemption included. Time always comes in as an argument: a behavior never reads a clock.

This module is part of the language core (the compiler reads the declarations); it imports only
``signals`` and ``units`` and nothing of the interpreter.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar, Protocol

from missionlang.signals import SignalSpec

ERROR_OUTCOME = "error"
QUANTITY_PATTERN = r"^\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\s*[^\s0-9.].*$"
PARAM_REF_PATTERN = r"^\$[A-Za-z_][A-Za-z0-9_]*$"
UNIT_KEYWORD = "x-unit"


class Status(str, Enum):
    RUNNING = "running"


class StopReason(str, Enum):
    """Why a behavior is stopped: it finished, the mission left its state, or it faulted."""

    OUTCOME = "outcome"
    PREEMPTED = "preempted"
    FAULT = "fault"
    SHUTDOWN = "shutdown"


@dataclass(frozen=True)
class StepResult:
    """What ``step`` returns: RUNNING or an outcome name, plus the commands for the adapter and
    the values of the signals the behavior publishes (names from its ``publishes``)."""

    status: Status | str
    commands: Mapping[str, Any] = field(default_factory=dict)
    signals: Mapping[str, Any] = field(default_factory=dict)

    @property
    def running(self) -> bool:
        return self.status is Status.RUNNING


class BehaviorContext(Protocol):
    """The read-only view a behavior gets of the platform (the interpreter provides it):
    the signal table of this tick (SI values), the current time and the state it runs in."""

    @property
    def signals(self) -> Mapping[str, Any]: ...

    @property
    def t(self) -> float: ...

    @property
    def state(self) -> str: ...


#: The resources a behavior may need (:attr:`Behavior.needs`), each with the standard signal
#: that says whether it is there (lint rule L015).
RESOURCES: Mapping[str, str] = {
    "arm_power": "arm.powered",
    "marker": "camera.markers_visible",
    "gripper": "gripper.engaged",
    "depth": "depth.points",
    "sdk_mode": "autopilot.sdk_mode",
}


class Behavior(ABC):
    """Base class of behavior plugins. Subclasses set the class attributes and the lifecycle."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    params_schema: ClassVar[Mapping[str, Any]] = {
        "type": "object", "additionalProperties": False, "properties": {}}
    success_outcomes: ClassVar[tuple[str, ...]] = ()
    failure_outcomes: ClassVar[tuple[str, ...]] = ()
    reads: ClassVar[tuple[str, ...]] = ()
    publishes: ClassVar[tuple[SignalSpec, ...]] = ()
    # True when the behavior can run forever without an outcome (it needs a timeout edge).
    can_block: ClassVar[bool] = True
    # What it cannot work without (RESOURCES), each with the failure outcome by which it reports
    # losing it, or None when it does not notice: then the mission must, with a guard or an
    # interrupt on the resource's signal (lint rule L015).
    needs: ClassVar[Mapping[str, str | None]] = {}
    # True for a behavior that brings the vehicle down onto the ground (``land``): the linter
    # (L016) counts a safety path through a state running it as one that lands.
    lands: ClassVar[bool] = False
    # The outcomes after which the vehicle is not flying under the executive's commands: on
    # the ground (motors never armed, landed) or with the pilot. L016 ends a path there.
    hands_off_outcomes: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def blocks(cls, params: Mapping[str, Any]) -> bool:
        """Whether a state running it with these params (compiled, SI) can run forever: the
        linter's question (rule L004). By default ``can_block``; a behavior that ends by
        itself for some params (``hover`` with a ``duration``) says so here."""
        return cls.can_block

    @classmethod
    def prepare(cls, params: Mapping[str, Any]) -> None:
        """Load what ``start`` and ``step`` will need with these params (compiled, SI): heavy
        modules, compiled functions. The interpreter calls it once for each state that runs
        the behavior, when it is built, before the mission's first tick, so that no tick
        imports or compiles (a plugin module itself stays light: ``missionlang validate``
        imports it). The default loads nothing."""
        return None

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        """Called once when the state is entered, with params in SI units and the entry time."""
        return None

    @abstractmethod
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        """Advance to time ``t``: RUNNING or one declared outcome, plus commands."""

    def stop(self, reason: StopReason) -> None:
        """Called on every exit of the state, preemption included."""
        return None


def outcomes_of(cls: type[Behavior]) -> tuple[str, ...]:
    """Every outcome a state running ``cls`` can produce, ``error`` included."""
    seen: dict[str, None] = {}
    for name in (*cls.success_outcomes, *cls.failure_outcomes, ERROR_OUTCOME):
        seen[name] = None
    return tuple(seen)


def quantity_param(
    unit: str,
    doc: str,
    *,
    default: float | str | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: float | None = None,
) -> dict[str, Any]:
    """The schema of a param that is a physical quantity: an SI number or a unit string.

    ``minimum``/``maximum`` are in SI units of ``unit``; the compiler converts the written value
    to SI before it checks them.
    """
    number: dict[str, Any] = {"type": "number"}
    if minimum is not None:
        number["minimum"] = minimum
    if maximum is not None:
        number["maximum"] = maximum
    if exclusive_minimum is not None:
        number["exclusiveMinimum"] = exclusive_minimum
    schema: dict[str, Any] = {
        "description": f"{doc} [{unit}]",
        UNIT_KEYWORD: unit,
        "anyOf": [
            number,
            {"type": "string", "pattern": QUANTITY_PATTERN},
            {"type": "string", "pattern": PARAM_REF_PATTERN},
        ],
    }
    if default is not None:
        schema["default"] = default
    return schema


def params_object(properties: Mapping[str, Mapping[str, Any]],
                  required: Sequence[str] = ()) -> dict[str, Any]:
    """A closed params schema (unknown params are errors)."""
    schema: dict[str, Any] = {
        "type": "object",
        "additionalProperties": False,
        "properties": dict(properties),
    }
    if required:
        schema["required"] = list(required)
    return schema
