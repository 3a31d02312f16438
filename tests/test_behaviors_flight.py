"""The built-in flight behaviors (takeoff, land, hover, goto, waypoints, arm): their contract,
their outcomes in the real ``sim`` adapter (pymunk physics, the behaviors' own controllers
sending ``rpyt``), their params' compile diagnostics, and the two flight missions."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml

from missionlang.adapters.sim import DEFAULT_WORLD, LANDED_HEIGHT_M, SimAdapter
from missionlang.behavior import Behavior, outcomes_of
from missionlang.compiler import compile_file, compile_text
from missionlang.control.arm import ArmConfig, PlanarArm
from missionlang.registry import behaviors
from missionlang.runner import RunOutcome, run_mission
from missionlang.testing import assert_behavior_conforms
from missionlang_behaviors.arm import FOLD_RAD, RIGHT_ANGLE_RAD, Arm
from missionlang_behaviors.goto import Goto
from missionlang_behaviors.hover import Hover
from missionlang_behaviors.land import Descent, Land
from missionlang_behaviors.takeoff import Takeoff
from missionlang_behaviors.waypoints import Waypoints

REPO = Path(__file__).resolve().parent.parent
FLIGHT = (Takeoff, Land, Hover, Goto, Waypoints, Arm)
HOVER_Z_M = 1.5

pytestmark = pytest.mark.sim


# ---------------------------------------------------------------------- contract
@pytest.mark.parametrize("cls", FLIGHT, ids=lambda c: c.name)
def test_conforms(cls: type[Behavior]) -> None:
    assert_behavior_conforms(cls)


def test_conforms_on_the_other_paths() -> None:
    assert_behavior_conforms(Takeoff, signals={"autopilot.sdk_mode": False})
    assert_behavior_conforms(Takeoff, signals={"autopilot.armed": False})
    assert_behavior_conforms(Land, signals={"autopilot.armed": False})
    assert_behavior_conforms(Goto, params={"controller": "mpc", "x": "20 cm"})
    assert_behavior_conforms(Waypoints, params={"points": [{"x": "10 cm"}], "relative": True})
    assert_behavior_conforms(Hover, params={"duration": "0.5 s"})
    for action in ("right_angle", "pose", "power_off"):
        assert_behavior_conforms(Arm, params={"action": action})


def test_registered_under_their_names() -> None:
    reg = behaviors()
    for cls in FLIGHT:
        assert reg.get(cls.name) is cls


def test_declarations() -> None:
    assert Takeoff.failure_outcomes == ("manual", "not_armed", "diverged")
    assert Land.failure_outcomes == ("manual", "not_disarmed", "diverged", "tipped")
    assert set(outcomes_of(Goto)) == set(outcomes_of(Waypoints)) == {"reached", "diverged",
                                                                      "error"}
    assert Hover.can_block and not any(c.can_block for c in FLIGHT if c is not Hover)
    assert Hover.blocks({}) and not Hover.blocks({"duration": 2.0})
    assert {"autopilot.sdk_mode", "autopilot.armed"} <= set(Takeoff.reads) & set(Land.reads)
    for cls in (Takeoff, Land, Hover, Goto, Waypoints):
        assert {s.name for s in cls.publishes} == {
            "flight.disturbance.x", "flight.disturbance.y", "flight.error.x", "flight.error.y",
            "flight.error.z", "flight.error.yaw", "flight.error.speed"}


# ---------------------------------------------------------------------- in the sim
@pytest.fixture(scope="module")
def hover_world(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default world with the vehicle starting in the air (1.5 m), armed."""
    text = DEFAULT_WORLD.read_text(encoding="utf-8")
    text, n = re.subn(r"^(start: \{x: 0 m, z: )0 m", rf"\g<1>{HOVER_Z_M} m", text, flags=re.M)
    assert n == 1, "the default world's start line changed"
    path = tmp_path_factory.mktemp("worlds") / "hovering.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def _one_state(behavior: str, params: dict[str, Any],
               first: tuple[str, dict[str, Any]] | None = None) -> str:
    """A mission running ``behavior`` once (after ``first``, a behavior and its params, has
    ended with a success); each outcome of it ends the mission in a state of that name."""
    cls = behaviors().get(behavior)
    states: dict[str, Any] = {"run": {"behavior": behavior, "with": params, "transitions": [
        {"outcome": o, "to": o} for o in outcomes_of(cls)]}}
    for outcome in outcomes_of(cls):
        states[outcome] = {"final": "success"}
    initial = "run"
    if first is not None:
        initial = "first"
        states["first"] = {"behavior": first[0], "with": first[1], "transitions": [
            {"outcome": o, "to": "run"} for o in behaviors().get(first[0]).success_outcomes]}
    return yaml.safe_dump({"missionlang": 1, "name": "probe", "initial": initial,
                           "states": states}, sort_keys=False)


class Flown:
    """A run of one behavior on the sim: its outcome, the signals of every tick, the adapter."""

    def __init__(self, behavior: str, params: dict[str, Any], world: Path | None,
                 until_s: float, *, seed: int = 0, before: Any = None,
                 first: tuple[str, dict[str, Any]] | None = None) -> None:
        result = compile_text(_one_state(behavior, params, first))
        assert result.ok, [d.message for d in result.diagnostics]
        assert result.mission is not None
        self.adapter = SimAdapter(seed=seed, world=world)
        if before is not None:
            before(self.adapter)
        self.ticks: list[dict[str, Any]] = []
        self.commands: set[str] = set()

        # The behavior's ticks and commands only: a one-state mission ends in the air, and the
        # last resort (S24) lands the vehicle after it.
        def on_tick(t: float, state: str, signals: Any) -> None:
            if state != "last_resort":
                self.ticks.append(dict(signals))

        original = self.adapter.command
        sent: list[tuple[float, Any]] = []

        def command(t: float, commands: Any) -> None:
            sent.append((t, tuple(commands)))
            original(t, commands)

        self.adapter.command = command  # type: ignore[method-assign]
        self.summary = run_mission(result.mission, self.adapter, seed=seed, until_s=until_s,
                                   on_tick=on_tick)
        lr = self.summary.last_resort
        end = lr["started_s"] if lr is not None else float("inf")
        for t, keys in sent:
            if t < end:
                self.commands.update(keys)
        self.outcome = self.summary.final_state

    @property
    def last(self) -> dict[str, Any]:
        return self.ticks[-1]

    def at(self) -> tuple[float, float]:
        return (self.last["pose.x"], self.last["pose.z"])


def test_takeoff_from_the_ground_arms_and_reaches_the_height() -> None:
    run = Flown("takeoff", {"height": "1.2 m"}, None, 20.0)
    assert run.ticks[0]["autopilot.armed"] is False
    assert run.ticks[0]["pose.z"] == pytest.approx(LANDED_HEIGHT_M, abs=0.01)
    assert run.outcome == "done"
    assert run.last["autopilot.armed"] is True
    assert run.last["pose.z"] == pytest.approx(1.2, abs=0.1)
    assert abs(run.last["velocity.z"]) <= 0.1
    assert {"motors", "rpyt"} <= run.commands and "position_setpoint" not in run.commands


def test_takeoff_refuses_in_manual_without_spinning_up() -> None:
    run = Flown("takeoff", {}, None, 5.0,
                before=lambda adapter: adapter.vehicle.set_sdk_mode(False))
    assert run.outcome == "manual"
    assert run.commands == set()
    assert run.last["autopilot.armed"] is False


def test_land_descends_disarms_and_ends_on_the_ground(hover_world: Path) -> None:
    # the arm hangs below the vehicle in this world: fold it first, as missions do
    run = Flown("land", {"speed": "0.4 m/s"}, hover_world, 30.0, first=("arm", {}))
    assert run.outcome == "done"
    assert run.last["autopilot.armed"] is False
    assert run.last["pose.z"] == pytest.approx(LANDED_HEIGHT_M, abs=0.02)
    # a steady descent at the commanded speed, not a fall
    assert min(t["velocity.z"] for t in run.ticks) > -0.6


@pytest.mark.parametrize("t", [-0.5, 0.0, 0.4, 1.0, 3.0])
def test_the_descents_derivatives_are_those_of_its_samples(t: float) -> None:
    """Descent.derivative(t, 1-4) (the feed-forward's jerk and snap) against central
    differences of sample(); x, y and yaw stay still."""
    descent = Descent((0.2, 0.0, 1.5), 0.3, 0.4, 1.0)
    h = 1e-5 if t > 0.0 else 0.0  # t is clamped to 0 before the start: one-sided there
    lo, hi = max(t - h, 0.0), t + h
    for order in (2, 3, 4):
        below = descent.sample(lo)[1] if order == 2 else descent.derivative(lo, order - 1)
        above = descent.sample(hi)[1] if order == 2 else descent.derivative(hi, order - 1)
        expected = (above - below) / (hi - lo) if hi > lo else descent.derivative(0.0, order)
        assert list(descent.derivative(t, order)) == pytest.approx(list(expected), rel=1e-4,
                                                                  abs=1e-9)
        assert list(descent.derivative(t, order)[[0, 1, 3]]) == [0.0, 0.0, 0.0]
    assert list(descent.derivative(t, 1)) == pytest.approx(list(descent.sample(t)[1]))


def test_land_hands_over_to_the_pilot(hover_world: Path) -> None:
    run = Flown("land", {}, hover_world, 5.0,
                before=lambda adapter: adapter.vehicle.set_sdk_mode(False))
    assert run.outcome == "manual" and run.commands == set()


def test_land_on_something_it_cannot_land_through_diverges(hover_world: Path) -> None:
    # the arm hanging straight down reaches the ground first and holds the vehicle up
    run = Flown("land", {}, hover_world, 30.0)
    assert run.outcome == "diverged"
    assert run.last["pose.z"] > 0.6 and run.last["autopilot.armed"] is True


@pytest.mark.parametrize("controller", ["accel", "mpc"])
def test_goto_reaches_the_target_with_either_controller(hover_world: Path,
                                                        controller: str) -> None:
    run = Flown("goto", {"x": "0.5 m", "z": "1.8 m", "controller": controller}, hover_world,
                20.0)
    assert run.outcome == "reached"
    assert math.dist(run.at(), (0.5, 1.8)) <= 0.08
    assert "rpyt" in run.commands and "position_setpoint" not in run.commands


def test_goto_tracks_its_reference_closely(hover_world: Path) -> None:
    """The feed-forward through the attitude's lag and the drag: a 1.1 m move (4 s) stays
    within 3 cm of its reference (it lagged by 4-6 cm with the earlier 0.4 s lead of the
    reference acceleration and the softer gains)."""
    run = Flown("goto", {"x": "-1.1 m"}, hover_world, 20.0)
    assert run.outcome == "reached"
    assert max(abs(t["flight.error.x"]) for t in run.ticks if "flight.error.x" in t) < 0.03
    assert max(abs(t["flight.error.z"]) for t in run.ticks if "flight.error.z" in t) < 0.02


def test_goto_fails_when_the_vehicle_strays_from_the_reference(hover_world: Path) -> None:
    # y is not simulated (the physics is planar), so a target off the plane cannot be tracked
    run = Flown("goto", {"y": "1 m", "max_error": "0.2 m"}, hover_world, 20.0)
    assert run.outcome == "diverged"


def test_waypoints_relative_and_absolute(hover_world: Path) -> None:
    relative = Flown("waypoints", {"relative": True, "min_duration": "2 s",
                                   "points": [{"x": "0.3 m"}, {"z": "0.2 m"}]},
                     hover_world, 30.0)
    assert relative.outcome == "reached"
    assert math.dist(relative.at(), (0.3, HOVER_Z_M + 0.2)) <= 0.08
    absolute = Flown("waypoints", {"min_duration": "2 s", "controller": "mpc",
                                   "points": [{"x": "0.3 m", "z": "1.7 m"}, {"x": "-0.2 m"}]},
                     hover_world, 30.0)
    assert absolute.outcome == "reached"
    assert math.dist(absolute.at(), (-0.2, 1.7)) <= 0.08
    # it went through the first point on the way
    assert any(math.dist((t["pose.x"], t["pose.z"]), (0.3, 1.7)) <= 0.08
               for t in absolute.ticks)


def test_hover_holds_for_its_duration(hover_world: Path) -> None:
    run = Flown("hover", {"duration": "3 s"}, hover_world, 10.0)
    assert run.outcome == "done"
    # done after 3 s (then the last resort lands the vehicle the one-state mission left)
    assert run.summary.transitions[-1]["t"] == pytest.approx(3.0, abs=0.05)
    assert max(math.dist((t["pose.x"], t["pose.z"]), (0.0, HOVER_Z_M))
               for t in run.ticks) <= 0.05


def test_hover_without_duration_blocks(hover_world: Path) -> None:
    run = Flown("hover", {"z": "1.7 m"}, hover_world, 8.0)
    assert run.summary.outcome is RunOutcome.TIMEOUT and run.outcome == "run"
    assert run.last["pose.z"] == pytest.approx(1.7, abs=0.05)


ARM = PlanarArm(ArmConfig(link_lengths_m=(0.30, 0.25)))


def _joints(run: Flown) -> tuple[float, float]:
    return (run.last["arm.joint1"], run.last["arm.joint2"])


def test_arm_folds_right_angle_and_poses(hover_world: Path) -> None:
    right = Flown("arm", {"action": "right_angle"}, hover_world, 15.0)
    assert right.outcome == "done"
    assert _joints(right) == pytest.approx(RIGHT_ANGLE_RAD, abs=0.05)
    fold = Flown("arm", {"action": "fold"}, hover_world, 15.0)
    assert fold.outcome == "done"
    assert _joints(fold) == pytest.approx(FOLD_RAD, abs=0.05)
    pose = Flown("arm", {"action": "pose", "x": "35 cm", "z": "20 cm"}, hover_world, 15.0)
    assert pose.outcome == "done"
    assert math.dist(ARM.forward(_joints(pose)).tolist(), (0.35, 0.2)) <= 0.02
    assert "arm_cartesian" in pose.commands


def test_arm_power_off_and_its_failures(hover_world: Path) -> None:
    off = Flown("arm", {"action": "power_off"}, hover_world, 5.0)
    assert off.outcome == "done" and off.last["arm.powered"] is False
    unpowered = Flown("arm", {"action": "fold"}, hover_world, 5.0,
                      before=lambda adapter: adapter.arm.set_power(False))
    assert unpowered.outcome == "unpowered"
    on = Flown("arm", {"action": "power_on"}, hover_world, 5.0,
               before=lambda adapter: adapter.arm.set_power(False))
    assert on.outcome == "done" and on.last["arm.powered"] is True
    far = Flown("arm", {"action": "pose", "x": "0.9 m", "z": "0 m"}, hover_world, 5.0)
    assert far.outcome == "unreachable"
    slow = Flown("arm", {"action": "right_angle", "timeout": "0.5 s"}, hover_world, 5.0)
    assert slow.outcome == "timed_out"


# ---------------------------------------------------------------------- params
def _problems(behavior: str, params: dict[str, Any]) -> list[str]:
    result = compile_text(_one_state(behavior, params))
    assert not result.ok
    return [d.message for d in result.diagnostics]


@pytest.mark.parametrize(("behavior", "params", "expected"), [
    ("goto", {"x": "5 s"}, "param 'x' of behavior 'goto': expected a length (m), got '5 s' "
                           "(a duration (s))"),
    ("goto", {"speed": "3 m/s"}, "param 'speed' of behavior 'goto' must be at most 1.5 m/s"),
    ("goto", {"controller": "pid"}, "expected one of 'accel', 'mpc'"),
    ("takeoff", {"height": "5 cm"}, "param 'height' of behavior 'takeoff' must be at least"),
    ("land", {"sped": "0.2 m/s"}, "behavior 'land' has no param 'sped'"),
    ("waypoints", {"relative": True}, "behavior 'waypoints' needs the param 'points'"),
    ("waypoints", {"points": []}, "param 'points' of behavior 'waypoints'"),
    ("waypoints", {"points": [{"x": "5 s"}]}, "param 'points' of behavior 'waypoints': '5 s' "
                                              "is not valid"),
    ("arm", {"action": "wave"}, "expected one of 'fold', 'right_angle', 'stretch', 'pose'"),
    ("hover", {"duration": "-1 s"}, "param 'duration' of behavior 'hover' must be at least"),
])
def test_bad_params_are_compile_diagnostics(behavior: str, params: dict[str, Any],
                                            expected: str) -> None:
    problems = _problems(behavior, params)
    assert any(expected in p for p in problems), problems


# ---------------------------------------------------------------------- the missions
@pytest.mark.parametrize("name", ["hover_land", "waypoint_tour"])
def test_flight_missions_succeed_in_the_sim(name: str) -> None:
    result = compile_file(REPO / "missions" / f"{name}.yaml")
    assert result.ok and result.mission is not None
    adapter = SimAdapter(seed=0, rate_hz=result.mission.rate_hz)
    ticks: list[tuple[str, dict[str, Any]]] = []
    summary = run_mission(result.mission, adapter, seed=0, until_s=120.0,
                          on_tick=lambda t, state, signals: ticks.append((state, dict(signals))))
    assert summary.outcome is RunOutcome.SUCCESS, summary.reason
    assert summary.final_state == "on_ground"
    assert not summary.faults
    assert adapter.vehicle.armed is False
    # never near the table's edge (x 0.6 m) below its top on the way up or down
    assert all(sig["pose.x"] < 0.25 for _, sig in ticks if sig["pose.z"] < 1.0)


@dataclass
class _Context:
    signals: dict[str, Any]
    t: float = 0.0
    state: str = "probe"


def _defaults(cls: type[Behavior]) -> dict[str, Any]:
    props = cls.params_schema["properties"]
    return {k: p["default"] for k, p in props.items() if "default" in p}


def test_the_estimates_pass_from_one_flight_behavior_to_the_next() -> None:
    """Take-off and a hover learn the steady disturbance (the wind of the default world, the
    sim's IMU bias the autopilot holds) and publish it as flight.disturbance.x; the next hover
    starts from that value, not from zero."""
    adapter = SimAdapter(seed=0)
    published: dict[str, Any] = {}
    ctx = _Context({})

    def tick(k: int, behavior: Behavior) -> Any:
        t = k / 50.0
        ctx.t, ctx.signals = t, {**adapter.observe(t), **published}
        result = behavior.step(ctx, t)
        published.update(result.signals)
        adapter.command(t, result.commands)
        return result

    takeoff, hover, then = Takeoff(), Hover(), Hover()
    ctx.signals = dict(adapter.observe(0.0))
    k = 0
    for behavior, params in ((takeoff, _defaults(Takeoff)),
                             (hover, {**_defaults(Hover), "duration": 8.0})):
        behavior.start(ctx, params, k / 50.0)
        while tick(k, behavior).running:
            k += 1
            assert k < 2000, f"{behavior.name} did not end"
        k += 1
    learnt = published["flight.disturbance.x"]
    assert abs(learnt) > 1e-3  # the hold is good: a few mm/s^2 are enough
    then.start(ctx, _defaults(Hover), k / 50.0)
    tick(k, then)
    # one tick changes it by Ki e dt, well under 1e-4 at this hold's error
    assert published["flight.disturbance.x"] == pytest.approx(learnt, abs=2e-4)
    alone = _Context(dict(adapter.observe(k / 50.0)))  # no flight.* signals: from zero
    fresh = Hover()
    fresh.start(alone, _defaults(Hover), k / 50.0)
    assert fresh.step(alone, k / 50.0).signals["flight.disturbance.x"] == 0.0


def test_flights_publish_their_tracking_errors() -> None:
    """The campaign's Table I errors come from flight.error.*: reference less measurement."""
    from missionlang.compiler import compile_file
    from missionlang.runner import run_mission

    mission = compile_file(REPO / "missions" / "hover_land.yaml").mission
    assert mission is not None
    samples: list[tuple[str, dict[str, float]]] = []

    def on_tick(t: float, state: str, signals: Any) -> None:
        samples.append((state, {k: v for k, v in signals.items() if k.startswith("flight.error")}))

    summary = run_mission(mission, SimAdapter(seed=3), on_tick=on_tick)
    assert summary.outcome.value == "success"
    hovering = [s for state, s in samples if state == "hovering"]
    assert hovering and all(set(s) == {"flight.error.x", "flight.error.y", "flight.error.z",
                                       "flight.error.yaw", "flight.error.speed"}
                            for s in hovering)
    assert max(abs(s["flight.error.z"]) for s in hovering) < 0.1  # it holds the hover
    climbing = [s for state, s in samples if state == "taking_off"]
    assert max(s.get("flight.error.speed", 0.0) for s in climbing) > 0.0


def test_land_on_its_side_is_tipped_not_done() -> None:
    """Down and disarmed but rolled or pitched past max_tilt: a crash, reported as one."""
    from types import SimpleNamespace

    from missionlang_behaviors.land import Land

    signals = {"pose.x": 0.0, "pose.y": 0.0, "pose.z": 0.3, "pose.roll": 0.0,
               "pose.pitch": 0.0, "pose.yaw": 0.0, "velocity.x": 0.0, "velocity.y": 0.0,
               "velocity.z": 0.0, "autopilot.armed": True, "autopilot.sdk_mode": True}
    params = {"speed": 0.3, "ramp": 1.0, "touchdown_height": 0.4, "still_speed": 0.05,
              "dwell": 0.5, "disarm_timeout": 2.0, "max_error": 1.0, "max_tilt": 0.35}
    for pitch, expected in ((0.1, "done"), (1.2, "tipped")):
        land = Land()
        ctx = SimpleNamespace(signals={**signals}, t=0.0, state="landing")
        land.start(ctx, params, 0.0)  # type: ignore[arg-type]
        ctx.signals.update({"autopilot.armed": False, "pose.pitch": pitch})
        assert land.step(ctx, 0.02).status == expected  # type: ignore[arg-type]


# ---------------------------------------------------------------------- disturbances
def _pushed_hover(hover_world: Path, newtons: float) -> Flown:
    from missionlang.faults import Fault

    return Flown("hover", {"duration": "10 s"}, hover_world, 15.0, before=lambda adapter:
                 adapter.schedule_faults([Fault("external_force", 2.0, 60.0,
                                                {"x": -newtons})]))


def test_hover_holds_a_sudden_5_newton_push_with_the_observer(hover_world: Path,
                                                              monkeypatch: Any) -> None:
    """The sensor press's force (the wall world's threshold, 3-5 N) applied as a sudden,
    lasting push: the disturbance observer holds it; the integral alone lets the vehicle
    stray past max_error (0.5 m) before it builds up."""
    from missionlang_behaviors import _flight

    held = _pushed_hover(hover_world, 5.0)
    assert held.outcome == "done"
    assert max(abs(t["flight.error.x"]) for t in held.ticks if "flight.error.x" in t) < 0.5
    assert abs(held.last["pose.x"]) < 0.1  # and it came back over its hold point
    monkeypatch.setattr(_flight.ReferenceFlight, "_compensate",
                        lambda self, t, signals, v: tuple(self._disturbance))
    assert _pushed_hover(hover_world, 5.0).outcome == "diverged"


def test_a_push_beyond_the_limit_is_diverged_at_once(hover_world: Path) -> None:
    """12 N is past the limit (a quarter of the 3.2 kg vehicle's weight, 7.8 N): 'diverged'
    within a second of the push, not after drifting away, and no crash."""
    run = _pushed_hover(hover_world, 12.0)
    assert run.outcome == "diverged"
    assert run.ticks[-1]["pose.x"] > -1.0
    assert len(run.ticks) / 50.0 < 2.0 + 1.5
    assert max(abs(t["pose.pitch"]) for t in run.ticks) < math.radians(45.0)


def test_the_observer_compensates_the_external_acceleration_less_the_drag() -> None:
    from missionlang_behaviors._flight import (
        DEADBAND_M_S2,
        DRAG_PER_S,
        MAX_DISTURBANCE_M_S2,
        ReferenceFlight,
    )

    flight = ReferenceFlight(observe=True)
    signals = {"estimator.external_acceleration.x": -1.0,
               "estimator.external_acceleration.y": 0.5}
    cx, cy, _ = flight._compensate(0.0, signals, (0.5, 0.0, 0.0))
    # the drag on the velocity through the estimator's filter (one sample: a tenth of it)
    ox, oy = -1.0 + DRAG_PER_S * 0.05, 0.5
    keep = (math.hypot(ox, oy) - DEADBAND_M_S2) / math.hypot(ox, oy)
    assert cx == pytest.approx(keep * ox) and cy == pytest.approx(keep * oy)
    assert not flight.overwhelmed
    calm = {"estimator.external_acceleration.x": 0.1}  # the wind, the arm: the integral's
    assert ReferenceFlight(observe=True)._compensate(0.0, calm, (0.0, 0.0, 0.0))[0] == 0.0
    blind = ReferenceFlight()  # the contact behaviors': no observer
    assert blind._compensate(0.0, signals, (0.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)
    strong = {"estimator.external_acceleration.x": -3.0 * MAX_DISTURBANCE_M_S2}
    cx, _, _ = flight._compensate(1.0, strong, (0.0, 0.0, 0.0))
    assert cx == pytest.approx(-MAX_DISTURBANCE_M_S2) and not flight.overwhelmed  # limited
    flight._compensate(1.49, strong, (0.0, 0.0, 0.0))
    assert not flight.overwhelmed
    flight._compensate(1.5, strong, (0.0, 0.0, 0.0))
    assert flight.overwhelmed
    flight._compensate(1.52, signals, (0.0, 0.0, 0.0))
    assert not flight.overwhelmed  # back within the limit
    missing = ReferenceFlight(observe=True)  # an adapter or an old log without the signal
    assert missing._compensate(0.0, {}, (0.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)
