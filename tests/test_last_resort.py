"""The last resort (docs/semantics.md S24): a run that ends with the vehicle flying under
nobody's control lands it, on the real sim; the summary, log and report say so; a last resort
that cannot get the vehicle down never lets a run say success; the pilot's switch and a
disarmed vehicle need none."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from missionlang.adapters.base import Adapter
from missionlang.adapters.last_resort import PositionLanding, under_nobodys_control
from missionlang.cli.app import app
from missionlang.compiler import compile_text
from missionlang.ir import Mission
from missionlang.runlog import read_log
from missionlang.runner import RunOutcome, run_mission
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue

REPO = Path(__file__).resolve().parent.parent

# Reaches its success state at once, wherever the vehicle is.
AT_ONCE = """missionlang: 1
name: at_once
rate: 50 Hz
initial: done
states:
  done: {final: success}
"""


def _compile(text: str, tmp_path: Path) -> Mission:
    result = compile_text(text, name="m.yaml", base_dir=tmp_path)
    assert result.mission is not None, [str(d) for d in result.diagnostics]
    return result.mission


class Hovering(Adapter):
    """A vehicle that stays in the air, armed, whatever it is told (no position loop unless
    ``loop``); ``sdk`` False means the pilot's switch is on manual."""

    name = "test_hovering"

    def __init__(self, *, sdk: bool = True, loop: bool = False) -> None:
        super().__init__()
        self.sdk, self.loop = sdk, loop
        self.commands: list[Mapping[str, Any]] = []

    def signals(self) -> SignalCatalogue:
        return SignalCatalogue(STANDARD_SIGNALS[n] for n in (
            "pose.x", "pose.y", "pose.z", "pose.yaw", "autopilot.armed", "autopilot.sdk_mode"))

    def capabilities(self) -> frozenset[str]:
        return frozenset({"position_setpoint", "yaw_setpoint"} if self.loop else set())

    def observe(self, t: float) -> Mapping[str, Any]:
        return {"pose.x": 0.0, "pose.y": 0.0, "pose.z": 1.5, "pose.yaw": 0.0,
                "autopilot.armed": True, "autopilot.sdk_mode": self.sdk}

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        if commands:
            self.commands.append(dict(commands))


def test_a_time_limit_in_the_air_lands_the_vehicle_on_the_sim(tmp_path: Path) -> None:
    summary_path, log = tmp_path / "s.json", tmp_path / "run.jsonl"
    result = CliRunner().invoke(app, [
        "run", str(REPO / "missions" / "hover_land.yaml"), "--until", "6 s",
        "--summary-json", str(summary_path), "--log", str(log)])
    assert result.exit_code == 1, result.output
    summary = json.loads(summary_path.read_text())
    assert summary["outcome"] == "timeout" and summary["ended_by"] == "last_resort"
    lr = summary["last_resort"]
    assert lr["cause"] == "time_limit" and lr["result"] == "landed"
    assert lr["started_s"] == pytest.approx(6.02) and lr["ended_s"] > lr["started_s"] + 3
    assert summary["sim_time_s"] == pytest.approx(lr["ended_s"])
    assert "last resort   landed at" in result.output
    data = read_log(log)
    assert [r["phase"] for r in data.of_type("last_resort")] == ["begin", "end"]
    last: dict[str, Any] = {}
    for r in data.of_type("obs"):
        last.update(r["signals"])
    # down on its gear (the body's centre 0.31 m up), motors off, not falling
    assert last["autopilot.armed"] is False
    assert last["pose.z"] == pytest.approx(0.31, abs=0.03)
    assert abs(last["velocity.z"]) < 0.05
    # a gentle descent: never faster than the last resort's 0.3 m/s and a margin
    speeds = [r["signals"]["velocity.z"] for r in data.of_type("telemetry")
              if r["state"] == "last_resort"]
    assert speeds and min(speeds) > -0.45


def test_a_success_reached_in_the_air_stays_success_once_landed(tmp_path: Path) -> None:
    from missionlang.adapters.sim import SimAdapter

    world = REPO / "tests" / "worlds" / "wall_airborne.yaml"
    summary = run_mission(_compile(AT_ONCE, tmp_path), SimAdapter(world=world))
    assert summary.outcome is RunOutcome.SUCCESS
    assert summary.ended_by == "last_resort" and summary.last_resort is not None
    assert summary.last_resort["cause"] == "final_state"
    assert summary.last_resort["result"] == "landed"


def test_no_last_resort_means_no_success(tmp_path: Path) -> None:
    adapter = Hovering()
    summary = run_mission(_compile(AT_ONCE, tmp_path), adapter)
    assert summary.outcome is RunOutcome.FAILURE and summary.exit_code == 1
    assert summary.last_resort is not None and summary.last_resort["result"] == "unavailable"
    assert "no last resort; it is still flying" in summary.reason


def test_a_last_resort_that_never_lands_times_out_and_fails(tmp_path: Path) -> None:
    adapter = Hovering(loop=True)  # takes setpoints, never comes down
    summary = run_mission(_compile(AT_ONCE, tmp_path), adapter)
    assert summary.outcome is RunOutcome.FAILURE
    assert summary.last_resort is not None and summary.last_resort["result"] == "timed_out"
    assert summary.last_resort["ended_s"] >= 180.0
    # it held, then brought the setpoint down; it never sent a command it does not have
    assert adapter.commands[0]["position_setpoint"] == [0.0, 0.0, 1.5]
    assert adapter.commands[-1]["position_setpoint"][2] < 0.0
    assert all(set(c) <= {"position_setpoint", "yaw_setpoint"} for c in adapter.commands)


def test_the_pilot_holding_the_vehicle_needs_no_last_resort(tmp_path: Path) -> None:
    summary = run_mission(_compile(AT_ONCE, tmp_path), Hovering(sdk=False))
    assert summary.outcome is RunOutcome.SUCCESS
    assert summary.ended_by == "final_state" and summary.last_resort is None


def test_a_second_ctrl_c_stops_the_landing_and_the_run_does_not_say_success(
        tmp_path: Path) -> None:
    def status(t: float, state: str) -> None:
        if state == "last_resort" and t > 1.0:
            raise KeyboardInterrupt

    summary = run_mission(_compile(AT_ONCE, tmp_path), Hovering(loop=True), status=status)
    assert summary.last_resort is not None and summary.last_resort["result"] == "interrupted"
    assert summary.outcome is RunOutcome.FAILURE


def test_position_landing_holds_descends_then_disarms() -> None:
    plan = PositionLanding(hold_s=1.0, descent_m_s=0.5, settle_s=0.5)
    plan.begin(0.0, {"pose.x": 1.0, "pose.y": 0.0, "pose.z": 2.0, "pose.yaw": 0.3,
                     "autopilot.armed": True})
    held = plan.step(0.5, {"pose.z": 2.0, "autopilot.armed": True})
    assert held.commands == {"position_setpoint": [1.0, 0.0, 2.0], "yaw_setpoint": 0.3}
    down = plan.step(2.0, {"pose.z": 1.5, "autopilot.armed": True})
    assert down.commands["position_setpoint"][2] == pytest.approx(1.5)
    assert "motors" not in down.commands
    # on the ground: the setpoint goes on down, the vehicle does not follow; then disarm
    steps = [plan.step(t, {"pose.z": 0.31, "autopilot.armed": True})
             for t in (5.0, 5.2, 5.4, 5.6)]
    assert "motors" not in steps[0].commands and steps[-1].commands["motors"] == "disarm"
    assert plan.step(5.8, {"pose.z": 0.31, "autopilot.armed": False}).done


def test_who_controls_the_vehicle() -> None:
    assert under_nobodys_control({"autopilot.armed": True, "autopilot.sdk_mode": True})
    assert under_nobodys_control({"autopilot.armed": True})  # no switch reported
    assert not under_nobodys_control({"autopilot.armed": True, "autopilot.sdk_mode": False})
    assert not under_nobodys_control({"autopilot.armed": False, "autopilot.sdk_mode": True})
    assert not under_nobodys_control({})
