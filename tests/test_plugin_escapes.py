"""A behavior cannot escape the runtime: SystemExit, GeneratorExit or any other BaseException
raised by a plugin (Ctrl-C aside) is a plugin fault like any exception — the state takes
``error``, the mission goes to its safe state, the run ends with a summary, never exit 0."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest

from missionlang.adapters.base import Adapter
from missionlang.behavior import Behavior, BehaviorContext, Status, StepResult, StopReason
from missionlang.compiler import compile_text
from missionlang.registry import behaviors
from missionlang.runner import RunOutcome, run_mission
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue


class Escaping(Behavior):
    """Raises ``Escaping.exc`` in ``Escaping.where``."""

    name = "test_escaping"
    success_outcomes = ("done",)
    exc: BaseException = SystemExit(0)
    where = "step"
    stops: list[StopReason] = []

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        if self.where == "start":
            raise self.exc

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        if self.where == "step":
            raise self.exc
        return StepResult(Status.RUNNING)

    def stop(self, reason: StopReason) -> None:
        Escaping.stops.append(reason)
        if self.where == "stop":
            raise self.exc


class Grounded(Adapter):
    """A platform whose vehicle stays on the ground, motors off."""

    name = "test_grounded"

    def signals(self) -> SignalCatalogue:
        return SignalCatalogue(STANDARD_SIGNALS[n] for n in ("pose.z", "autopilot.armed"))

    def capabilities(self) -> frozenset[str]:
        return frozenset()

    def observe(self, t: float) -> Mapping[str, Any]:
        return {"pose.z": 0.0, "autopilot.armed": False}

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        return None


MISSION = """missionlang: 1
name: escape
rate: 50 Hz
initial: work
safe_state: safe
states:
  work:
    behavior: test_escaping
    transitions:
      - outcome: done
        to: ok
      - after: 1 s
        to: ok
  ok: {final: success}
  safe: {final: failure}
"""


@pytest.fixture(autouse=True)
def registered() -> Iterator[None]:
    behaviors().register(Escaping, replace=True)
    Escaping.stops = []
    yield
    behaviors().unregister(Escaping.name)


@pytest.mark.parametrize("exc", [SystemExit(0), SystemExit(3), GeneratorExit(),
                                 BaseException("odd")], ids=repr)
@pytest.mark.parametrize("where", ["start", "step"])
def test_a_base_exception_in_a_behavior_is_a_fault(tmp_path: Path, exc: BaseException,
                                                   where: str) -> None:
    Escaping.exc, Escaping.where = exc, where
    mission = compile_text(MISSION, name="m.yaml", base_dir=tmp_path).mission
    assert mission is not None
    summary = run_mission(mission, Grounded())
    assert summary.outcome is RunOutcome.FAILURE and summary.exit_code == 1
    assert summary.final_state == "safe"
    assert [f["where"] for f in summary.faults] == [where]
    assert type(exc).__name__ in summary.faults[0]["message"]
    assert Escaping.stops == [StopReason.FAULT]


def test_a_base_exception_in_stop_is_reported_and_the_state_left(tmp_path: Path) -> None:
    Escaping.exc, Escaping.where = SystemExit(0), "stop"
    mission = compile_text(MISSION, name="m.yaml", base_dir=tmp_path).mission
    assert mission is not None
    summary = run_mission(mission, Grounded())
    assert summary.final_state == "ok" and summary.outcome is RunOutcome.SUCCESS
    assert [f["where"] for f in summary.faults] == ["stop"]


def test_ctrl_c_in_a_behavior_is_still_the_operators(tmp_path: Path) -> None:
    Escaping.exc, Escaping.where = KeyboardInterrupt(), "step"
    mission = compile_text(MISSION, name="m.yaml", base_dir=tmp_path).mission
    assert mission is not None
    summary = run_mission(mission, Grounded())
    assert summary.outcome is RunOutcome.INTERRUPTED and summary.exit_code == 130


class Wild(Behavior):
    """Commands a thrust of 1e308: finite, and nonsense."""

    name = "test_wild"
    success_outcomes = ("done",)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"rpyt": {"roll_rad": 0.0, "pitch_rad": 0.0,
                                                    "yaw_rate_rad_s": 0.0,
                                                    "thrust_normalised": 1e308}})


@pytest.mark.parametrize("adapter_name", ["sim", "kinematic"])
def test_a_command_out_of_its_range_is_rejected_as_a_fault(tmp_path: Path,
                                                          adapter_name: str) -> None:
    from missionlang.adapters import adapters

    behaviors().register(Wild, replace=True)
    try:
        mission = compile_text(MISSION.replace("test_escaping", "test_wild"), name="m.yaml",
                               base_dir=tmp_path).mission
        assert mission is not None
        adapter = adapters().get(adapter_name)(rate_hz=mission.rate_hz)
        summary = run_mission(mission, adapter, until_s=0.5)
    finally:
        behaviors().unregister(Wild.name)
    messages = [f["message"] for f in summary.faults if f["where"] == "command"]
    assert messages and all("rpyt.thrust_normalised 1e+308 is outside its range [0, 100]" in m
                            for m in messages)
