"""The runner: real interpreter, real adapters, real run logs. Preflight end to end, time limits,
determinism and replay, overruns, events (script and live), plugin faults that end in the safe
state, adapter faults, Ctrl-C, the estimator hook and the clocks."""

from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest

from missionlang.adapters.base import AdapterError
from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.replay import ReplayAdapter
from missionlang.behavior import (
    Behavior,
    BehaviorContext,
    Status,
    StepResult,
    StopReason,
    params_object,
    quantity_param,
)
from missionlang.clock import RealTimeClock, SimulatedClock, make_clock
from missionlang.compiler import compile_file, compile_text
from missionlang.diagnostics import Severity
from missionlang.ir import Mission
from missionlang.registry import behaviors
from missionlang.runlog import read_log
from missionlang.runner import (
    InteractiveEvents,
    RunOutcome,
    ScheduledEvent,
    load_events,
    run_mission,
)

REPO = Path(__file__).resolve().parent.parent
PREFLIGHT_TRACE = [
    ("waiting_for_handover", "settling", "when"),
    ("settling", "checks.battery", "outcome"),
    ("checks.battery", "checks.arm_power", "when"),
    ("checks.arm_power", "checks.camera", "when"),
    ("checks.camera", "checks.passed", "when"),
    ("checks.passed", "waiting_for_go", "outcome"),
    ("waiting_for_go", "ready", "event"),
]


# ---------------------------------------------------------------------- test behaviors
class GotoZ(Behavior):
    """Fly to a height; 'reached' when within 1 cm of it (noise decides the exact tick)."""

    name = "test_goto_z"
    params_schema = params_object({"z": quantity_param("m", "Target height", default=1.0)})
    success_outcomes = ("reached",)
    reads = ("pose.z",)

    def start(self, ctx: BehaviorContext, params: Mapping[str, Any], t: float) -> None:
        self.z = float(params["z"])

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        if abs(ctx.signals["pose.z"] - self.z) < 0.01:
            return StepResult("reached")
        return StepResult(Status.RUNNING, {"position_setpoint": [0.0, 0.0, self.z]})


class Sleepy(Behavior):
    """Blocks one step for a whole second (a plugin doing I/O in step)."""

    name = "test_sleepy"
    success_outcomes = ("done",)

    def __init__(self) -> None:
        self.slept = False

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        if not self.slept:
            self.slept = True
            time.sleep(1.0)
            return StepResult(Status.RUNNING)
        return StepResult("done")


class Holder(Behavior):
    """Runs until stopped, commanding a hover; remembers why it was stopped."""

    name = "test_holder"
    success_outcomes = ("done",)
    stops: list[StopReason] = []

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"position_setpoint": [0.0, 0.0, 1.0]})

    def stop(self, reason: StopReason) -> None:
        Holder.stops.append(reason)


class Warp(Behavior):
    """Commands something no adapter has, and a malformed setpoint."""

    name = "test_warp"
    success_outcomes = ("done",)

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING, {"warp_drive": 9, "position_setpoint": "up",
                                           "gripper": "engage"})


def _faulty(mode: str) -> type[Behavior]:
    def start(self: Behavior, ctx: BehaviorContext, params: Mapping[str, Any],
              t: float) -> None:
        if mode == "start":
            raise RuntimeError("boom in start")

    def step(self: Behavior, ctx: BehaviorContext, t: float) -> Any:
        if mode == "step":
            raise RuntimeError("boom in step")
        if mode == "none":
            return None
        if mode == "nan":
            return StepResult(Status.RUNNING, {"position_setpoint": [0.0, 0.0, math.nan]})
        return StepResult("done")

    def stop(self: Behavior, reason: StopReason) -> None:
        if mode == "stop":
            raise RuntimeError("boom in stop")

    return type(f"Faulty_{mode}", (Behavior,), {
        "name": f"test_faulty_{mode}", "success_outcomes": ("done",),
        "start": start, "step": step, "stop": stop})


FAULT_MODES = {"start": "start", "step": "step", "none": "result", "nan": "commands",
               "stop": "stop"}
TEST_BEHAVIORS = [GotoZ, Sleepy, Holder, Warp, *(_faulty(m) for m in FAULT_MODES)]


@pytest.fixture(autouse=True)
def test_behaviors() -> Iterator[None]:
    reg = behaviors()
    for cls in TEST_BEHAVIORS:
        reg.register(cls, replace=True)
    yield
    for cls in TEST_BEHAVIORS:
        reg.unregister(cls.name)


def _compile(text: str, tmp_path: Path) -> Mission:
    result = compile_text(text, name="m.yaml", base_dir=tmp_path)
    assert result.mission is not None, [str(d) for d in result.diagnostics]
    return result.mission


@pytest.fixture(scope="module")
def preflight() -> Mission:
    result = compile_file(REPO / "missions" / "preflight.yaml")
    assert result.mission is not None
    return result.mission


HOP = """missionlang: 1
name: hop
rate: 50 Hz
initial: takeoff
safe_state: failed
states:
  takeoff:
    behavior: test_goto_z
    with: {z: 1 m}
    transitions:
      - outcome: reached
        to: hover
  hover:
    transitions:
      - when: pose.z > 0.98 for 300 ms
        to: land
  land:
    behavior: test_goto_z
    with: {z: 0 m}
    transitions:
      - outcome: reached
        to: done
  done: {final: success}
  failed: {final: failure}
"""


def _noisy_world(tmp_path: Path) -> Path:
    world = tmp_path / "noisy.yaml"
    world.write_text("noise: {position: 5 mm, velocity: 1 cm/s}\n", encoding="utf-8")
    return world


def _trace(summary_or_log: Any) -> list[tuple[Any, ...]]:
    if isinstance(summary_or_log, Path):
        return [(r["t"], r["from"], r["to"], r["trigger"], r["transition"], r["event"],
                 r["outcome"], r["recovery"]) for r in read_log(summary_or_log).transitions()]
    return [(tr["t"], tr["from"], tr["to"], tr["trigger"], tr["recovery"])
            for tr in summary_or_log.transitions]


# ---------------------------------------------------------------------- end to end
def test_preflight_succeeds_on_go(preflight: Mission) -> None:
    summary = run_mission(preflight, KinematicAdapter(rate_hz=preflight.rate_hz),
                          events_script=[ScheduledEvent(3.0, "go")])
    assert summary.outcome is RunOutcome.SUCCESS and summary.exit_code == 0
    assert summary.final_state == "ready"
    assert [(t["from"], t["to"], t["trigger"]) for t in summary.transitions] == PREFLIGHT_TRACE
    assert [t["t"] for t in summary.transitions] == [1.0, 1.5, 1.5, 1.5, 1.7, 1.7, 3.0]
    assert summary.sim_time_s == 3.0 and summary.ticks == 151
    assert summary.faults == [] and summary.unhandled_events == []
    assert set(summary.to_json()) >= {"outcome", "final_state", "sim_time_s", "wall_time_s",
                                      "ticks", "transitions", "unhandled_events", "faults"}


def test_until_ends_in_timeout(preflight: Mission) -> None:
    summary = run_mission(preflight, KinematicAdapter(), until_s=1.2)
    assert summary.outcome is RunOutcome.TIMEOUT and summary.exit_code == 1
    assert summary.sim_time_s == pytest.approx(1.2) and summary.ticks == 61
    assert summary.final_state == "settling"
    assert "time limit of 1.2 s" in summary.reason


def test_same_mission_and_seed_give_identical_traces(tmp_path: Path) -> None:
    mission = _compile(HOP, tmp_path)
    world = _noisy_world(tmp_path)
    logs = []
    for i, seed in enumerate((7, 7, 8)):
        log = tmp_path / f"run{i}.jsonl"
        summary = run_mission(mission, KinematicAdapter(seed=seed, world=world), seed=seed,
                              log_path=log, until_s=20.0)
        assert summary.outcome is RunOutcome.SUCCESS, summary.reason
        logs.append(log)
    first, again, other = (read_log(p) for p in logs)
    assert _trace(logs[0]) == _trace(logs[1])
    assert first.of_type("obs") == again.of_type("obs")  # bit for bit
    assert first.of_type("obs") != other.of_type("obs")  # the seed does matter
    assert [r["to"] for r in first.transitions()] == ["hover", "land", "done"]


def test_replaying_a_log_gives_the_identical_trace(tmp_path: Path) -> None:
    mission = _compile(HOP, tmp_path)
    log = tmp_path / "run.jsonl"
    original = run_mission(mission, KinematicAdapter(seed=3, world=_noisy_world(tmp_path)),
                           seed=3, log_path=log, until_s=20.0)
    replay_log = tmp_path / "replay.jsonl"
    replayed = run_mission(mission, ReplayAdapter(world=log, rate_hz=mission.rate_hz),
                           log_path=replay_log, until_s=20.0)
    assert _trace(log) == _trace(replay_log) and len(_trace(log)) == 3
    # The recording flies nothing: its replay ends with the mission, before the landing the
    # original's last resort flew (S24; the kinematic vehicle was still settling), whose ticks
    # and observations the original has on top.
    assert original.ended_by == "last_resort" and original.last_resort is not None
    assert replayed.ended_by == "final_state" and replayed.last_resort is None
    assert replayed.outcome is original.outcome
    assert replayed.ticks + original.last_resort["ticks"] == original.ticks
    mission_obs = [r for r in read_log(log).of_type("obs") if r["t"] <= replayed.sim_time_s]
    assert read_log(replay_log).of_type("obs") == mission_obs


def test_replay_redelivers_recorded_events(preflight: Mission, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    run_mission(preflight, KinematicAdapter(), log_path=log,
                events_script=[ScheduledEvent(0.0, "gogo"), ScheduledEvent(2.5, "go")])
    replay_log = tmp_path / "replay.jsonl"
    summary = run_mission(preflight, ReplayAdapter(world=log), log_path=replay_log)
    assert summary.outcome is RunOutcome.SUCCESS
    assert _trace(log) == _trace(replay_log)
    assert summary.unhandled_events == [{"t": 0.0, "event": "gogo"}]  # pending at the start
    sources = {r["source"] for r in read_log(replay_log).of_type("event")}
    assert sources == {"adapter"}


def test_replay_past_the_recorded_end_is_an_adapter_fault(preflight: Mission,
                                                          tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    run_mission(preflight, KinematicAdapter(), log_path=log, until_s=1.0)
    summary = run_mission(preflight, ReplayAdapter(world=log), until_s=5.0)
    assert summary.outcome is RunOutcome.FAILURE
    assert summary.faults[-1]["where"] == "observe()"
    assert "no observation at t=1.02" in summary.faults[-1]["message"]
    assert summary.ticks == 51


# ---------------------------------------------------------------------- overruns
def test_a_step_that_sleeps_a_second_is_an_overrun(tmp_path: Path) -> None:
    mission = _compile("""missionlang: 1
name: sleepy
initial: nap
states:
  nap:
    behavior: test_sleepy
    transitions:
      - outcome: done
        to: end
  end: {final: success}
""", tmp_path)
    log = tmp_path / "run.jsonl"
    summary = run_mission(mission, KinematicAdapter(), log_path=log, until_s=1.0)
    assert summary.outcome is RunOutcome.SUCCESS
    overruns = read_log(log).of_type("overrun")
    assert len(overruns) == 1 and summary.overruns == 1
    assert overruns[0]["tick_wall_s"] >= 1.0
    assert overruns[0]["period_s"] == pytest.approx(0.02)
    assert overruns[0]["t"] == pytest.approx(0.02)  # the first step


def test_in_real_time_a_stalling_step_is_a_fault_the_mission_handles(tmp_path: Path) -> None:
    """S26: on the wall clock a tick of 3 periods or more stops the behavior with 'error'."""
    mission = _compile("""missionlang: 1
name: sleepy
initial: nap
safe_state: stalled
states:
  nap:
    behavior: test_sleepy
    transitions:
      - outcome: done
        to: end
  end: {final: success}
  stalled: {final: failure}
""", tmp_path)
    summary = run_mission(mission, KinematicAdapter(), realtime=True, until_s=1.5)
    assert summary.final_state == "stalled" and summary.outcome is RunOutcome.FAILURE
    assert [f["where"] for f in summary.faults] == ["overrun"]
    assert "more than 3 periods" in summary.faults[0]["message"]


# ---------------------------------------------------------------------- events
def test_events_script_loads_sorted_with_warnings(tmp_path: Path) -> None:
    script = tmp_path / "events.yaml"
    script.write_text("- {at: 12 s, event: go}\n- {at: 500 ms, event: gogo}\n"
                      "- {at: 3, event: cancel}\n", encoding="utf-8")
    events, problems = load_events(script, ["go", "cancel", "abort"])
    assert [(e.at_s, e.event) for e in events] == [(0.5, "gogo"), (3.0, "cancel"),
                                                    (12.0, "go")]
    assert len(problems) == 1 and problems[0].severity is Severity.WARNING
    p = problems[0]
    assert (p.line, p.column, p.code) == (2, 23, "ML304")
    assert p.hint and "did you mean 'go'?" in p.hint


@pytest.mark.parametrize("text, where", [
    ("at: 1 s\n", (1, 1, "ML203")),
    ("- {at: 1 s}\n", (1, 3, "ML202")),
    ("- {at: 1 s, event: go, when: now}\n", (1, 24, "ML201")),
    ("- {at: 2 m, event: go}\n", (1, 8, "ML306")),
    ("- {at: -1 s, event: go}\n", (1, 8, "ML313")),
    ("- {at: 1 s, event: two words}\n", (1, 20, "ML203")),
    ("- go\n", (1, 3, "ML203")),
    ("- {at: 1 s, event: go\n", (1, 3, "ML100")),
])
def test_bad_events_scripts_are_located(tmp_path: Path, text: str,
                                        where: tuple[int, int, str]) -> None:
    script = tmp_path / "events.yaml"
    script.write_text(text, encoding="utf-8")
    events, problems = load_events(script, ["go"])
    errors = [d for d in problems if d.severity is Severity.ERROR]
    assert errors, problems
    assert (errors[0].line, errors[0].column, errors[0].code) == where
    assert errors[0].file == str(script)


def test_undeclared_event_is_delivered_and_logged_unhandled(preflight: Mission,
                                                            tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    summary = run_mission(preflight, KinematicAdapter(), until_s=1.0, log_path=log,
                          events_script=[ScheduledEvent(0.5, "launch_rockets")])
    assert summary.unhandled_events == [{"t": 0.5, "event": "launch_rockets"}]
    assert read_log(log).of_type("unhandled_event") == [
        {"type": "unhandled_event", "t": 0.5, "event": "launch_rockets"}]


def test_interactive_events_reach_the_running_mission(preflight: Mission) -> None:
    read_fd, write_fd = os.pipe()
    warnings: list[str] = []
    with os.fdopen(read_fd, encoding="utf-8") as stream, \
            os.fdopen(write_fd, "w", encoding="utf-8") as typed:
        source = InteractiveEvents(stream, declared=preflight.events, warn=warnings.append)
        source.start()
        sent = []

        def status(t: float, state: str) -> None:
            if state == "waiting_for_go" and not sent:
                sent.append(t)
                typed.write("?! lunch  # a comment\ngo\n")
                typed.flush()
                deadline = time.monotonic() + 5
                while source.pending() < 2 and time.monotonic() < deadline:
                    time.sleep(0.005)

        summary = run_mission(preflight, KinematicAdapter(), until_s=10.0,
                              interactive_source=source, status=status)
    assert summary.outcome is RunOutcome.SUCCESS, summary.reason
    assert summary.transitions[-1]["trigger"] == "event"
    assert summary.unhandled_events[0]["event"] == "lunch"
    assert any("'?!' is not an event name" in w for w in warnings)
    assert any("event 'lunch' is not declared" in w for w in warnings)


# ---------------------------------------------------------------------- plugin faults
FAULTY = """missionlang: 1
name: faulty
initial: work
safe_state: safe
states:
  work:
    behavior: {behavior}
    transitions:
      - outcome: done
        to: finished
  safe:
    transitions:
      - after: 100 ms
        to: failed
  finished: {{final: success}}
  failed: {{final: failure}}
"""


@pytest.mark.parametrize("mode", ["start", "step", "none", "nan"])
def test_plugin_faults_end_in_the_safe_state(mode: str, tmp_path: Path) -> None:
    mission = _compile(FAULTY.format(behavior=f"test_faulty_{mode}"), tmp_path)
    log = tmp_path / "run.jsonl"
    summary = run_mission(mission, KinematicAdapter(), log_path=log, until_s=2.0)
    assert summary.outcome is RunOutcome.FAILURE  # the run itself ended normally
    assert [(t["from"], t["to"]) for t in summary.transitions] == [("work", "safe"),
                                                                   ("safe", "failed")]
    assert summary.transitions[0]["recovery"] is True
    assert summary.transitions[0]["trigger"] == "unhandled_failure"
    assert summary.faults[0]["where"] == FAULT_MODES[mode]
    fault = read_log(log).of_type("fault")[0]
    assert fault["state"] == "work"
    if mode in ("start", "step"):
        assert "Traceback" in fault["detail"] and f"boom in {mode}" in fault["detail"]


def test_a_plugin_raising_in_stop_is_logged_and_the_state_left(tmp_path: Path) -> None:
    mission = _compile(FAULTY.format(behavior="test_faulty_stop"), tmp_path)
    summary = run_mission(mission, KinematicAdapter(), until_s=2.0)
    assert summary.outcome is RunOutcome.SUCCESS
    assert summary.final_state == "finished"
    assert [f["where"] for f in summary.faults] == ["stop"]


def test_unknown_and_malformed_commands_are_faults(tmp_path: Path) -> None:
    mission = _compile("""missionlang: 1
name: warp
initial: go
states:
  go:
    behavior: test_warp
    transitions:
      - after: 200 ms
        to: end
  end: {final: success}
""", tmp_path)
    adapter = KinematicAdapter()
    summary = run_mission(mission, adapter, until_s=1.0)
    assert summary.outcome is RunOutcome.SUCCESS
    wheres = [(f["where"], f["message"]) for f in summary.faults]
    unknown = [m for w, m in wheres if "no command 'warp_drive'" in m]
    assert len(unknown) == 1  # once per run, not once per tick
    assert any("rejected a command: position_setpoint" in m for _, m in wheres)
    assert adapter.observe(0.2)["gripper.engaged"] is True  # the good command went through


class _FailingAdapter(KinematicAdapter):
    name = "test_failing"

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        self.closed = False

    def observe(self, t: float) -> Mapping[str, Any]:
        if t >= 0.5:
            raise OSError("serial link lost")
        return super().observe(t)

    def close(self) -> None:
        self.closed = True


def test_an_adapter_fault_ends_the_run_as_failure(preflight: Mission) -> None:
    adapter = _FailingAdapter()
    summary = run_mission(preflight, adapter, until_s=5.0)
    assert summary.outcome is RunOutcome.FAILURE and summary.exit_code == 1
    assert "failed in observe(): OSError: serial link lost" in summary.reason
    assert summary.faults[-1]["t"] == 0.5 and summary.sim_time_s == pytest.approx(0.48)
    assert adapter.closed


# ---------------------------------------------------------------------- Ctrl-C
HOLD = """missionlang: 1
name: hold
initial: hold
states:
  hold:
    behavior: test_holder
    transitions:
      - outcome: done
        to: end
  end: {final: success}
"""


def test_keyboard_interrupt_stops_the_behavior_and_writes_the_end(tmp_path: Path) -> None:
    mission = _compile(HOLD, tmp_path)
    Holder.stops.clear()
    log = tmp_path / "run.jsonl"

    def status(t: float, state: str) -> None:
        if t >= 0.5:
            raise KeyboardInterrupt

    summary = run_mission(mission, KinematicAdapter(), log_path=log, status=status)
    assert summary.outcome is RunOutcome.INTERRUPTED and summary.exit_code == 130
    assert Holder.stops == [StopReason.SHUTDOWN]
    assert read_log(log).end is not None


def test_sigint_stops_after_the_current_tick(tmp_path: Path) -> None:
    mission = _compile(HOLD, tmp_path)
    Holder.stops.clear()
    # A suite started with SIGINT ignored (nohup) must still test the handler: the runner
    # keeps an ignored SIGINT ignored, as it should for such a process, so install Python's.
    original = signal.signal(signal.SIGINT, signal.default_int_handler)
    previous = signal.getsignal(signal.SIGINT)

    def status(t: float, state: str) -> None:
        if t == 0.3:
            signal.raise_signal(signal.SIGINT)

    try:
        summary = run_mission(mission, KinematicAdapter(), status=status, until_s=5.0)
    finally:
        after = signal.getsignal(signal.SIGINT)
        signal.signal(signal.SIGINT, original)
    assert summary.outcome is RunOutcome.INTERRUPTED
    # that tick finished, no other of the mission's ran; the vehicle, in the air, was landed
    assert summary.transitions == [] and summary.ended_by == "last_resort"
    assert summary.last_resort is not None and summary.last_resort["cause"] == "interrupted"
    assert summary.last_resort["started_s"] == pytest.approx(0.32)
    assert summary.last_resort["result"] == "landed"
    assert Holder.stops == [StopReason.SHUTDOWN]
    assert after is previous  # the handler is put back


def test_an_error_in_the_callers_hook_propagates_after_a_clean_stop(tmp_path: Path) -> None:
    mission = _compile(HOLD, tmp_path)
    Holder.stops.clear()
    log = tmp_path / "run.jsonl"

    def status(t: float, state: str) -> None:
        raise ValueError("display gone")

    with pytest.raises(ValueError, match="display gone"):
        run_mission(mission, KinematicAdapter(), log_path=log, status=status)
    assert Holder.stops == [StopReason.SHUTDOWN]
    end = read_log(log).end
    assert end is not None and end["outcome"] == "failure"
    assert "ValueError: display gone" in end["reason"]


# ---------------------------------------------------------------------- hooks and clocks
class _Doubler:
    def update(self, t: float, signals: Mapping[str, Any]) -> Mapping[str, Any]:
        return {"estimator.thrust_gain": 2.0}


class _Broken:
    def update(self, t: float, signals: Mapping[str, Any]) -> Mapping[str, Any]:
        raise ZeroDivisionError("no data yet")


def test_estimator_hook(tmp_path: Path) -> None:
    mission = _compile("""missionlang: 1
name: est
initial: a
states:
  a:
    transitions:
      - when: estimator.thrust_gain > 1.5
        to: b
  b: {final: success}
""", tmp_path)
    summary = run_mission(mission, KinematicAdapter(), until_s=1.0,
                          estimators=[_Broken(), _Doubler()])
    assert summary.outcome is RunOutcome.SUCCESS
    assert summary.faults and summary.faults[0]["where"] == "estimator"


def test_clock_times_are_computed_not_accumulated() -> None:
    clock = SimulatedClock(50.0)
    assert clock.time_of(150_000) == 3000.0
    assert clock.time_of(3) == 3 / 50
    assert clock.tick_at_or_after(2.0) == 100
    assert clock.tick_at_or_after(0.0) == 0
    assert clock.tick_at_or_after(0.011) == 1
    c = SimulatedClock(3.0)
    assert c.tick_at_or_after(1.0) == 3
    assert isinstance(make_clock(10, realtime=True), RealTimeClock)
    with pytest.raises(ValueError):
        SimulatedClock(0)


def test_realtime_clock_paces_and_reanchors() -> None:
    clock = RealTimeClock(100.0)
    clock.start()
    began = time.monotonic()
    for k in range(11):
        clock.wait_for(k)
    assert time.monotonic() - began >= 0.095
    now = [0.0]
    late = RealTimeClock(10.0, monotonic=lambda: now[0])
    late.start()
    now[0] = 1.0  # tick 1 was due at 0.1 s: 0.9 s late
    late.wait_for(1)
    assert late.reanchored == 1
    now[0] = 1.05
    late.wake()  # wait returns at once once woken
    late.wait_for(2)


def test_realtime_run_takes_wall_time(preflight: Mission) -> None:
    summary = run_mission(preflight, KinematicAdapter(), until_s=0.3, realtime=True)
    assert summary.outcome is RunOutcome.TIMEOUT
    assert summary.wall_time_s >= 0.28


def test_adapter_errors_carry_hints() -> None:
    err = AdapterError("x", hint="y")
    assert err.message == "x" and err.hint == "y"


def test_a_signal_handler_wakes_a_sleeping_realtime_clock() -> None:
    """Ctrl-C's handler calls wake(): it only sets a flag (an Event.set there can deadlock on
    the lock of the Event.wait it interrupts), and the sliced wait notices it at once."""
    import signal

    clock = RealTimeClock(0.5)  # the next tick is 2 s away
    clock.start()
    old = signal.signal(signal.SIGALRM, lambda signum, frame: clock.wake())
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.05)
        began = time.monotonic()
        clock.wait_for(1)
        waited = time.monotonic() - began
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert 0.04 <= waited < 0.5
