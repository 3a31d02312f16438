"""The behavior conformance checker: every registered behavior and the template pass, and each
kind of broken behavior fails with its own readable message."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any

import pytest

from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    StopReason,
    params_object,
    quantity_param,
)
from missionlang.registry import PluginLoadError, behaviors
from missionlang.signals import SignalSpec, SignalType
from missionlang.testing import SMOKE_STATE, assert_behavior_conforms, check_behavior
from missionlang_behaviors._template import TemplateHold


@pytest.mark.parametrize("name", behaviors().names())
def test_every_registered_behavior_conforms(name: str) -> None:
    loaded = dict(behaviors().load_all())
    cls = loaded[name]
    assert not isinstance(cls, PluginLoadError), cls.message
    assert_behavior_conforms(cls)


def test_the_template_conforms_and_is_not_registered() -> None:
    assert check_behavior(TemplateHold) == []
    assert check_behavior(TemplateHold, signals={"autopilot.armed": False}) == []
    assert "template_hold" not in behaviors().names()


class Good(Behavior):
    """A conforming behavior the broken variants below each change in one way."""

    name = "good_probe"
    summary = "Finish with 'done' after 'duration'."
    params_schema = params_object({
        "duration": quantity_param("s", "How long", default="100 ms", minimum=0.0,
                                   maximum=10.0),
        "mode": {"description": "How to finish", "enum": ["soft", "hard"], "default": "soft"},
    })
    success_outcomes = ("done",)
    failure_outcomes = ("lost",)
    reads = ("pose.z",)
    can_block = False

    def __init__(self) -> None:
        self.until_s = 0.0

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.until_s = t + params["duration"]

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        status: Status | str = "done" if t >= self.until_s else Status.RUNNING
        return StepResult(status, {"z_m": ctx.signals["pose.z"], "hold": True,
                                   "mode": "soft", "setpoint": [0.0, 0.0, 1.0]})


def test_good_conforms() -> None:
    assert check_behavior(Good) == []
    assert_behavior_conforms(Good)


class RaisesInStep(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        raise RuntimeError("boom")


class ReturnsNone(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return None  # type: ignore[return-value]


class UndeclaredOutcome(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult("finished")


class NanCommand(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"thrust": math.nan})


class InfInListCommand(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"setpoint": [0.0, math.inf]})


class ObjectCommand(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"target": object()})


class MissingDescription(Good):
    params_schema = params_object({"duration": {"type": "number", "default": 1.0}})


class BadUnit(Good):
    params_schema = params_object({"duration": quantity_param("parsec", "How long")})


class DefaultOutOfRange(Good):
    params_schema = params_object({
        "duration": quantity_param("s", "How long", default="20 s", maximum=10.0)})


class DefaultWrongDimension(Good):
    params_schema = params_object({"duration": quantity_param("s", "How long", default="5 cm")})


class BareDefaultNotSi(Good):
    params_schema = params_object({"duration": quantity_param("ms", "How long", default=500)})


class DefaultNotAQuantity(Good):
    params_schema = params_object({"duration": quantity_param("s", "How long", default="soon")})


class PlainDefaultInvalid(Good):
    params_schema = params_object({
        "duration": quantity_param("s", "How long", default=0.1),
        "mode": {"description": "How to finish", "enum": ["soft", "hard"], "default": "gentle"},
    })


class OpenSchema(Good):
    params_schema = {"type": "object",
                     "properties": {"duration": quantity_param("s", "How long", default=0.1)}}


class InvalidSchema(Good):
    params_schema = {"type": "object", "additionalProperties": False,
                     "properties": {"duration": {"type": "duration", "description": "x"}}}


class RequiredUnknown(Good):
    params_schema = params_object({
        "duration": quantity_param("s", "How long", default=0.1),
        "missing": {"description": "x", "type": "number"},
    }, required=["duration", "nope"])


class OverlappingOutcomes(Good):
    success_outcomes = ("done", "lost")
    failure_outcomes = ("lost",)


class DeclaresError(Good):
    failure_outcomes = ("error",)


class OutcomeIsAString(Good):
    success_outcomes = ("done")  # the slip under test: a string, not a tuple


class OutcomeNotIdentifier(Good):
    success_outcomes = ("done", "not done")


class WrongStartSignature(Good):
    def start(self, ctx: BehaviorContext, params: Mapping[str, Any]) -> None:  # type: ignore[override]
        self.until_s = 0.1


class AsyncStep(Good):
    async def step(self, ctx: BehaviorContext, t: float) -> StepResult:  # type: ignore[override]
        return StepResult(Status.RUNNING)


class StaticStop(Good):
    @staticmethod
    def stop(reason: StopReason) -> None:  # type: ignore[override]
        return None


class NeedsArguments(Good):
    def __init__(self, gain: float) -> None:
        super().__init__()


class StringRunning(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult("running")


class RaisesInStart(Good):
    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        raise KeyError("target")


class RaisesInStop(Good):
    def stop(self, reason: StopReason) -> None:
        raise RuntimeError("cannot release")


class ReadsUndeclared(Good):
    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING if ctx.signals["battery.percent"] > 20 else "lost")


_instances = itertools.count()


class NotDeterministic(Good):
    def __init__(self) -> None:
        super().__init__()
        # State shared between instances stands in for a clock or an unseeded random source.
        self.lag_s = 0.02 * (next(_instances) % 2)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.until_s = t + 0.1 + self.lag_s


class BadName(Good):
    name = "good-probe"


class NoSummary(Good):
    summary = "  "


class BlockingFlagNotBool(Good):
    can_block = 0  # type: ignore[assignment]


class NeverEnds(Good):
    success_outcomes = ()
    failure_outcomes = ()

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


class BadRead(Good):
    reads = ("pose.z", "pose..x")


class PublishesNotSpec(Good):
    publishes = ("probe.level",)  # type: ignore[assignment]


class PublishesConflict(Good):
    publishes = (SignalSpec("pose.z", SignalType.BOOL, source="behavior:good_probe"),)


class PublishesUndeclared(Good):
    publishes = (SignalSpec("probe.level", SignalType.FLOAT, "m"),)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, signals={"probe.levle": 1.0})


class PublishesWrongType(Good):
    publishes = (SignalSpec("probe.seen", SignalType.BOOL),)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, signals={"probe.seen": 1.0})


class NotABehavior:
    name = "thing"


BROKEN: list[tuple[Any, str]] = [
    (RaisesInStep, "step(ctx, 0) raised RuntimeError: boom"),
    (ReturnsNone, "step(ctx, 0) returned None (NoneType), not a missionlang.behavior.StepResult"),
    (UndeclaredOutcome, "step(ctx, 0) returned the outcome 'finished', which it does not "
                        "declare (declared: 'done', 'error', 'lost')"),
    (NanCommand, "step(ctx, 0) returned command 'thrust' = nan: NaN and infinity cannot be "
                 "commanded"),
    (InfInListCommand, "returned command 'setpoint' = [0.0, inf]: NaN and infinity cannot be "
                       "commanded"),
    (ObjectCommand, "returned command 'target' = <object object at"),
    (MissingDescription, "param 'duration' has no description"),
    (BadUnit, "param 'duration': unit 'parsec' is not one missionlang knows: unknown unit "
              "'parsec'"),
    (DefaultOutOfRange, "param 'duration': default '20 s' (20 s) is out of range: it must be "
                        "<= 10"),
    (DefaultWrongDimension, "param 'duration': default '5 cm' is a length (m), but the unit 's' "
                            "is a duration (s)"),
    (BareDefaultNotSi, "param 'duration': default 500 is a bare number, which is read as SI "
                       "(500 s), not in 'ms'; write it as '500 ms' or in s"),
    (DefaultNotAQuantity, "param 'duration': default 'soon' is not a quantity"),
    (PlainDefaultInvalid, "param 'mode': default 'gentle' does not match its own schema: "
                          "'gentle' is not one of ['soft', 'hard']"),
    (OpenSchema, "params_schema must set \"additionalProperties\": false"),
    (InvalidSchema, "params_schema is not a valid Draft 2020-12 schema: 'duration' is not valid "
                    "under any of the given schemas (at $.properties.duration.type)"),
    (RequiredUnknown, "params_schema requires 'nope', which is not in its properties"),
    (OverlappingOutcomes, "outcomes ['lost'] are declared both as success and as failure"),
    (DeclaresError, "'error' must not be declared: every behavior can end with it"),
    (OutcomeIsAString, "success_outcomes must be a tuple of names, got 'done'; write ('done',)"),
    (OutcomeNotIdentifier, "success_outcomes: 'not done' is not an identifier"),
    (WrongStartSignature, "start(self, ctx: 'BehaviorContext', params: 'Mapping[str, Any]') -> "
                          "'None' does not accept the documented arguments "
                          "start(self, ctx, params, t)"),
    (AsyncStep, "step must be a plain function step(self, ctx, t)"),
    (StaticStop, "stop must be a plain method stop(self, reason), not a staticmethod"),
    (NeedsArguments, "NeedsArguments() failed (a behavior must be instantiable without "
                     "arguments): TypeError:"),
    (StringRunning, "returned the string 'running' as status: use Status.RUNNING"),
    (RaisesInStart, "start(ctx, {'duration': 0.1, 'mode': 'soft'}, 0.0) raised KeyError: "
                    "'target'"),
    (RaisesInStop, "stop(StopReason.PREEMPTED) raised RuntimeError: cannot release"),
    (ReadsUndeclared, "it read the signal 'battery.percent' without declaring it in reads"),
    (NotDeterministic, "two smoke runs with the same inputs differ from t="),
    (BadName, "name must be an identifier"),
    (NoSummary, "summary must be a non-empty line"),
    (BlockingFlagNotBool, "can_block must be True or False, got 0"),
    (NeverEnds, "can_block is False but no outcome is declared, so it can never end"),
    (BadRead, "reads: invalid signal name 'pose..x'"),
    (PublishesNotSpec, "publishes: 'probe.level' is not a missionlang.signals.SignalSpec"),
    (PublishesConflict, "publishes: signal 'pose.z' is declared by 'adapter' as float [m] and "
                        "redefined by 'behavior:good_probe' as bool [1]"),
    (PublishesUndeclared, "published the signal 'probe.levle', which it does not declare in "
                          "publishes"),
    (PublishesWrongType, "published 'probe.seen' = 1.0: a bool signal takes True or False"),
    (NotABehavior, "is not a subclass of missionlang.behavior.Behavior"),
]


@pytest.mark.parametrize(("cls", "expected"), BROKEN, ids=[c.__name__ for c, _ in BROKEN])
def test_broken_behaviors_are_caught(cls: type[Behavior], expected: str) -> None:
    problems = check_behavior(cls)
    assert any(expected in p for p in problems), problems
    with pytest.raises(AssertionError) as err:
        assert_behavior_conforms(cls)
    assert expected in str(err.value)
    assert str(err.value).startswith(f"behavior {cls.__qualname__}")


def test_one_problem_per_smoke_run_not_one_per_tick() -> None:
    problems = check_behavior(NanCommand)
    assert len(problems) == 1, problems


def test_odd_class_attributes_never_escape() -> None:
    class Odd(Good):
        success_outcomes = 5  # type: ignore[assignment]
        params_schema = {"type": "object", "additionalProperties": False,
                         "properties": {"x": {"description": "x", "default": object()}}}

    problems = check_behavior(Odd)
    assert "success_outcomes must be a tuple of names, got 5" in problems
    assert any(p.startswith("params_schema must be plain JSON data") for p in problems)


class Recorder(Good):
    """Records what the smoke run hands it."""

    seen: list[tuple[str, Any]] = []  # shared on purpose: the probe reads it back
    params_schema = params_object({
        "amplitude": quantity_param("m", "How far", default="5 cm", exclusive_minimum=0.0),
        "period": quantity_param("s", "How slow", exclusive_minimum=0.0),
        "gain": quantity_param("1", "How hard"),
        "mode": {"description": "How", "enum": ["soft", "hard"]},
        "target": {"description": "What", "type": "string", "examples": ["package"]},
    }, required=["period", "mode", "target"])
    reads = ("pose.z", "battery.percent", "autopilot.armed", "gripper.engaged",
             "camera.markers_visible", "t")

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.seen.append(("params", dict(params)))
        self.seen.append(("readonly", not hasattr(ctx.signals, "__setitem__")))
        self.seen.append(("state", ctx.state))
        self.until_s = t + 0.04

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        self.seen.append(("tick", (t, ctx.t, ctx.signals["t"])))
        self.seen.append(("signals", {name: ctx.signals[name] for name in self.reads}))
        return super().step(ctx, t)


def test_the_smoke_run_gives_si_params_and_plausible_signals() -> None:
    Recorder.seen.clear()
    assert check_behavior(Recorder) == []
    seen = Recorder.seen
    # gain is optional without a default: the behavior gets none, as from the compiler.
    assert ("params", {"amplitude": 0.05, "period": 1.0, "mode": "soft",
                       "target": "package"}) in seen
    assert ("readonly", True) in seen and ("state", SMOKE_STATE) in seen
    ticks = [value for kind, value in seen if kind == "tick"]
    assert ticks[:3] == [(0.0, 0.0, 0.0), (0.02, 0.02, 0.02), (0.04, 0.04, 0.04)]
    assert len(ticks) == 2 * 3  # two runs (determinism), each ending with 'done' at 0.04 s
    signals = next(value for kind, value in seen if kind == "signals")
    assert signals == {"pose.z": 0.0, "battery.percent": 100.0, "autopilot.armed": True,
                       "gripper.engaged": False, "camera.markers_visible": 0, "t": 0.0}


def test_params_and_signals_can_be_given() -> None:
    Recorder.seen.clear()
    assert check_behavior(Recorder, params={"period": "250 ms", "mode": "hard"},
                          signals={"pose.z": 1.5}) == []
    params = next(value for kind, value in Recorder.seen if kind == "params")
    assert params["period"] == 0.25 and params["mode"] == "hard"
    signals = next(value for kind, value in Recorder.seen if kind == "signals")
    assert signals["pose.z"] == 1.5
    problems = check_behavior(Recorder, params={"perod": 1.0, "mode": "medium"})
    assert "check_behavior(params=...) names 'perod', which is not a param" in problems
    assert any(p.startswith("check_behavior(params=...): 'mode': 'medium' is not one of")
               for p in problems)


def test_a_required_param_without_any_usable_value_is_reported() -> None:
    class NeedsTarget(Good):
        params_schema = params_object({"target": {"description": "What", "type": "string"}},
                                      required=["target"])

        def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
            self.until_s = t + 0.1

    problems = check_behavior(NeedsTarget)
    assert problems == ["param 'target' is required and has no default: give its schema "
                        "\"examples\" or pass check_behavior(params=...) so the smoke run can "
                        "start it"]
    assert check_behavior(NeedsTarget, params={"target": "package"}) == []


def test_a_passing_class_is_stepped_until_its_outcome() -> None:
    calls: list[str] = []

    class Counted(Good):
        def step(self, ctx: BehaviorContext, t: float) -> StepResult:
            calls.append("step")
            return super().step(ctx, t)

        def stop(self, reason: StopReason) -> None:
            calls.append(f"stop:{reason.value}")

    assert check_behavior(Counted) == []
    # duration 100 ms: steps at 0, 20, ..., 100 ms, then stop as preempted; twice.
    assert calls == (["step"] * 6 + ["stop:preempted"]) * 2


def test_mapping_commands_are_one_level_of_finite_fields() -> None:
    from missionlang.testing import _command_problem

    assert _command_problem({"roll_rad": 0.0, "pitch_rad": 0.1, "mode": "x", "on": True}) \
        is None
    assert _command_problem({"roll_rad": float("nan")}) == \
        "field 'roll_rad': NaN and infinity cannot be commanded"
    assert _command_problem({"nested": {"a": 1}}) == \
        "field 'nested': a mapping command holds numbers, bools and strings"
    assert _command_problem({1: 2.0}) == "a mapping command has text keys, not int"
