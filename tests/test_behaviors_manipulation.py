"""The manipulation and perception behaviors (select_package, visual_servo, poke_grasp, place,
track_roi, press, check_adhesion, release, retreat): their contract, their outcomes in the
real ``sim`` adapter (pymunk physics: a real magnetic grasp, a real adhesive bond, the
behaviors' own controllers sending ``rpyt``), failures through injected faults, their params'
compile diagnostics, and missions/visual_servo.yaml."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml

from missionlang.adapters.sim import DEFAULT_WORLD, SimAdapter
from missionlang.behavior import Behavior, outcomes_of
from missionlang.compiler import compile_file, compile_text
from missionlang.faults import Fault
from missionlang.registry import behaviors
from missionlang.runner import RunOutcome, run_mission
from missionlang.testing import assert_behavior_conforms
from missionlang_behaviors._manipulation import Poke, ServoReference, end_effector
from missionlang_behaviors.check_adhesion import CheckAdhesion
from missionlang_behaviors.place import Place
from missionlang_behaviors.poke_grasp import PokeGrasp
from missionlang_behaviors.press import Press
from missionlang_behaviors.release import Release
from missionlang_behaviors.retreat import Retreat
from missionlang_behaviors.select_package import SelectPackage, destinations, select
from missionlang_behaviors.track_roi import TrackRoi
from missionlang_behaviors.visual_servo import VisualServo

REPO = Path(__file__).resolve().parent.parent
MANIPULATION = (SelectPackage, VisualServo, PokeGrasp, Place, TrackRoi, Press, CheckAdhesion,
                Release, Retreat)
GROUPS = [{"destination": 21, "packages": [11]}, {"destination": 22, "packages": [12]},
          {"destination": 23, "packages": [13]}]
PRE_PICK = {"x": "-0.61 m", "z": "0.35 m"}
ARM_FORWARD = {"action": "pose", "x": "0.18 m", "z": "0.51 m"}

pytestmark = pytest.mark.sim


# ---------------------------------------------------------------------- contract
@pytest.mark.parametrize("cls", MANIPULATION, ids=lambda c: c.name)
def test_conforms(cls: type[Behavior]) -> None:
    assert_behavior_conforms(cls)


def test_conforms_on_the_other_paths() -> None:
    seen = ({"id": 11, "x": 1.0, "y": 0.0, "z": 0.83, "yaw": 0.0, "distance": 1.0,
             "age": 0.0},)
    assert_behavior_conforms(SelectPackage, signals={"camera.detections": seen})
    assert_behavior_conforms(VisualServo, params={"marker": 11, "hold": True},
                             signals={"camera.detections": seen})
    assert_behavior_conforms(VisualServo, params={"frame": "surface"})
    assert_behavior_conforms(PokeGrasp, params={"marker": 11},
                             signals={"camera.detections": seen, "gripper.engaged": True})
    assert_behavior_conforms(Place, params={"marker": 11}, signals={"camera.detections": seen})
    assert_behavior_conforms(Press, params={"hold": "0 s"},
                             signals={"estimator.contact_force.x": -5.0})
    assert_behavior_conforms(CheckAdhesion, params={"hold": "0 s"},
                             signals={"estimator.contact_force.x": 2.0})
    assert_behavior_conforms(Retreat, signals={"roi.normal_x": -1.0, "roi.x": 2.5})


def test_registered_under_their_names() -> None:
    reg = behaviors()
    for cls in MANIPULATION:
        assert reg.get(cls.name) is cls


def test_declarations() -> None:
    assert set(outcomes_of(SelectPackage)) == {"selected", "none_visible", "error"}
    assert set(outcomes_of(VisualServo)) == {"reached", "lost", "error"}
    assert set(outcomes_of(PokeGrasp)) == {"grasped", "lost", "error"}
    assert set(outcomes_of(Place)) == {"placed", "lost", "dropped", "error"}
    assert set(outcomes_of(TrackRoi)) == {"tracked", "lost", "error"}
    assert set(outcomes_of(Press)) == {"contact", "error"}
    assert set(outcomes_of(CheckAdhesion)) == {"adhered", "detached", "error"}
    assert set(outcomes_of(Release)) == {"released", "error"}
    assert set(outcomes_of(Retreat)) == {"done", "diverged", "error"}
    assert {s.name for s in SelectPackage.publishes} >= {
        "target.id", "target.destination", "target.x", "target.y", "target.z"}
    assert {s.name for s in TrackRoi.publishes} >= {
        "roi.x", "roi.y", "roi.z", "roi.normal_x", "roi.normal_y", "roi.normal_z"}
    # Every param documents itself; quantities carry their unit.
    for cls in MANIPULATION:
        for key, prop in cls.params_schema["properties"].items():
            assert prop.get("description"), (cls.name, key)


def test_servo_reference_moves_its_goal_and_pokes_smoothly() -> None:
    poke = Poke((0.0, 0.0, -1.0), 0.07, 0.4, delay_s=0.5)
    ref = ServoReference([0.0, 0.0, 1.0, 0.0], [0.5, 0.0, 1.2, 0.0], 2.0, poke)
    assert ref.duration_s == math.inf and ref.approach_s == 2.0
    p, v, a = ref.sample(0.0)
    assert list(p) == [0.0, 0.0, 1.0, 0.0] and not any(v) and not any(a)
    ref.move_goal([0.6, 0.0, 1.2, 0.0])  # the marker was measured again
    p, v, _ = ref.sample(2.0)
    assert p[0] == pytest.approx(0.6) and v[0] == pytest.approx(0.0)
    assert ref.sample(2.4)[0][2] == pytest.approx(1.2)  # holding the stand-off (delay)
    # the poke starts at rest and pushes along its direction only, by up to the amplitude
    lows = [ref.sample(2.5 + k * 0.01)[0][2] for k in range(300)]
    assert min(lows) == pytest.approx(1.2 - 0.07, abs=1e-4) and max(lows) <= 1.2 + 1e-12
    assert ref.sample(2.51)[1][2] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("t", [0.3, 1.0, 1.7, 2.6, 3.3, 4.9])
def test_servo_reference_derivatives_match_differences_of_its_samples(t: float) -> None:
    """derivative(t, 1-4) (the feed-forward's jerk and snap) against central differences of
    sample(), over the approach and the poke."""
    poke = Poke((0.6, 0.0, -0.8), 0.07, 0.4, delay_s=0.5)
    ref = ServoReference([0.0, 0.0, 1.0, 0.0], [0.5, 0.0, 1.2, 0.3], 2.0, poke)
    h = 1e-4
    lower = [ref.sample(t - h)[1], ref.sample(t - h)[2], ref.derivative(t - h, 3)]
    upper = [ref.sample(t + h)[1], ref.sample(t + h)[2], ref.derivative(t + h, 3)]
    for order in (2, 3, 4):
        finite = (upper[order - 2] - lower[order - 2]) / (2 * h)
        assert ref.derivative(t, order) == pytest.approx(finite, rel=1e-5, abs=1e-5)
    assert list(ref.derivative(t, 1)) == pytest.approx(list(ref.sample(t)[1]), abs=1e-12)
    with pytest.raises(ValueError, match="order"):
        ref.derivative(t, 5)


def test_the_end_effector_from_the_joints_matches_the_sim(picked: Run) -> None:
    signals = picked.ticks[-1][2]
    x, z = end_effector(signals, 0.30, 0.25, 0.10)
    pad_x, pad_z = picked.last_pad  # the sim's pad at that same tick
    assert math.hypot(x - pad_x, z - pad_z) < 0.006


# ---------------------------------------------------------------------- compile diagnostics
def _mission(behavior: str, params: dict[str, Any]) -> str:
    cls = behaviors().get(behavior)
    states: dict[str, Any] = {"run": {"behavior": behavior, "with": params, "transitions": [
        {"outcome": o, "to": "end"} for o in outcomes_of(cls)]}, "end": {"final": "success"}}
    if cls.can_block:
        states["run"]["transitions"].append({"after": "30 s", "to": "end"})
    return yaml.safe_dump({"missionlang": 1, "name": "probe", "initial": "run",
                           "states": states}, sort_keys=False)


@pytest.mark.parametrize(("behavior", "params", "words"), [
    ("select_package", {}, ["groups"]),
    ("select_package", {"groups": [{"packages": [11]}]}, ["destination"]),
    ("select_package", {"groups": [{"destination": 21, "packages": []}]}, ["packages"]),
    ("visual_servo", {"frame": "wall"}, ["frame", "marker", "surface"]),
    ("visual_servo", {"marker": 11, "x": "3 s"}, ["x", "m"]),
    ("poke_grasp", {"amplitude": "2 m"}, ["amplitude"]),
    ("poke_grasp", {"hold": "-1 s"}, ["hold"]),
    ("press", {"force": "0 N"}, ["force"]),
    ("check_adhesion", {"timeout": "5 m"}, ["timeout", "s"]),
    ("retreat", {"distanse": "1 m"}, ["distanse", "distance"]),
    ("track_roi", {"frames": 0}, ["frames"]),
    ("place", {"marker": "twenty-one"}, ["marker"]),
])
def test_param_errors_are_compile_diagnostics(behavior: str, params: dict[str, Any],
                                              words: list[str]) -> None:
    result = compile_text(_mission(behavior, params))
    assert not result.ok
    # the message names the param, the hint says what it is, the path and line point at it
    assert all(d.code in ("ML302", "ML306") and d.line > 0 for d in result.diagnostics)
    text = " ".join(f"{d.message} {d.hint or ''} {d.path} {d.source_line}"
                    for d in result.diagnostics)
    for word in words:
        assert word in text, text


def test_the_defaults_compile() -> None:
    for cls in MANIPULATION:
        params = {"groups": GROUPS} if cls is SelectPackage else {}
        result = compile_text(_mission(cls.name, params))
        assert result.ok, (cls.name, [d.message for d in result.diagnostics])


# ---------------------------------------------------------------------- worlds and runs
def _world(tmp: Path, name: str, source: Path, replacements: list[tuple[str, str]]) -> Path:
    text = source.read_text(encoding="utf-8")
    for pattern, repl in replacements:
        text, n = re.subn(pattern, repl, text, flags=re.M)
        assert n == 1, f"the world file changed: {pattern!r}"
    path = tmp / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


NO_RANDOM_FAULTS = [(r"attach_failure_probability: [0-9.]+", "attach_failure_probability: 0"),
                    (r"marker_loss_probability: [0-9.]+", "marker_loss_probability: 0"),
                    (r"frame_drop_probability: [0-9.]+", "frame_drop_probability: 0")]
WALL = REPO / "tests" / "worlds" / "wall_airborne.yaml"


@pytest.fixture(scope="module")
def worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The table world airborne at 1.4 m without random faults (faults are injected), the
    same near the shelf, and the wall world with a sure and with a failing adhesive."""
    tmp = tmp_path_factory.mktemp("worlds")
    air = [(r"^(start: \{x: )0 m, z: 0 m", r"\g<1>0 m, z: 1.4 m"), *NO_RANDOM_FAULTS]
    shelf = [(r"^(start: \{x: )0 m, z: 0 m", r"\g<1>2.2 m, z: 1.4 m"), *NO_RANDOM_FAULTS]
    return {
        "table": _world(tmp, "table_air", DEFAULT_WORLD, air),
        "shelf": _world(tmp, "shelf_air", DEFAULT_WORLD, shelf),
        "wall": _world(tmp, "wall", WALL, [(r"failure_probability: [0-9.]+",
                                            "failure_probability: 0")]),
        "wall_fails": _world(tmp, "wall_fails", WALL, [(r"failure_probability: [0-9.]+",
                                                        "failure_probability: 1")]),
    }


def _chain(steps: list[tuple[str, str, dict[str, Any], str]], timeout_s: float = 20.0,
           enter: dict[str, list[Any]] | None = None) -> str:
    """A mission of states run in order: (state, behavior, params, the outcome that goes on).
    Any other outcome ends the mission in a final state named after it (success, so the tests
    read which one); each state also has an ``after: timeout_s`` edge to ``timed_out``."""
    states: dict[str, Any] = {}
    finals: set[str] = {"done", "timed_out"}
    for i, (name, behavior, params, goes_on) in enumerate(steps):
        nxt = steps[i + 1][0] if i + 1 < len(steps) else "done"
        transitions: list[dict[str, Any]] = []
        for outcome in outcomes_of(behaviors().get(behavior)):
            target = nxt if outcome == goes_on else f"{name}_{outcome}"
            if target != nxt:
                finals.add(target)
            transitions.append({"outcome": outcome, "to": target})
        transitions.append({"after": f"{timeout_s} s", "to": "timed_out"})
        states[name] = {"behavior": behavior, "with": params, "transitions": transitions}
        if enter and name in enter:
            states[name]["enter"] = enter[name]
    for final in finals:
        states[final] = {"final": "success"}
    return yaml.safe_dump({"missionlang": 1, "name": "chain", "initial": steps[0][0],
                           "states": states}, sort_keys=False)


class Run:
    """A chain flown on the sim: the final state, every tick's signal table and state, the
    adapter (its pymunk bodies, gripper and adhesive)."""

    def __init__(self, text: str, world: Path, until_s: float = 60.0, *, seed: int = 0,
                 faults: tuple[Fault, ...] = ()) -> None:
        result = compile_text(text)
        assert result.ok, [d.message for d in result.diagnostics]
        assert result.mission is not None
        self.adapter = SimAdapter(seed=seed, world=world)
        if faults:
            self.adapter.schedule_faults(list(faults))
        self.ticks: list[tuple[float, str, dict[str, Any]]] = []
        self.entered: dict[str, float] = {}
        self.stuck_at_release: bool | None = None
        adapter = self.adapter

        self.max_normal_force_n = 0.0  # the adhesive payload's contact with the wall
        self.last_pad = (math.nan, math.nan)

        def on_tick(t: float, state: str, signals: Any) -> None:
            if state == "last_resort":  # after the mission (S24): not the behavior's
                return
            self.ticks.append((t, state, dict(signals)))
            arm = adapter.arm  # where the sim's pad is at the mission's last tick
            pad = arm.end_effector_body.local_to_world(arm.end_effector_local_m)
            self.last_pad = (float(pad.x), float(pad.y))
            self.entered.setdefault(state, t)
            if adapter.adhesive is not None:
                self.max_normal_force_n = max(self.max_normal_force_n,
                                              adapter.adhesive.normal_force_n)

        original = adapter.command

        def command(t: float, commands: Any) -> None:
            if "gripper" in commands and adapter.adhesive is not None:
                self.stuck_at_release = adapter.adhesive.stuck
            original(t, commands)

        adapter.command = command  # type: ignore[method-assign]
        self.summary = run_mission(result.mission, adapter, seed=seed, until_s=until_s,
                                   on_tick=on_tick)
        self.final = self.summary.final_state

    def last(self, state: str) -> dict[str, Any]:
        return [s for _, st, s in self.ticks if st == state][-1]

    def in_state(self, state: str) -> list[tuple[float, dict[str, Any]]]:
        return [(t, s) for t, st, s in self.ticks if st == state]


PICK = [("arm_up", "arm", ARM_FORWARD, "done"),
        ("select", "select_package", {"groups": GROUPS}, "selected"),
        ("pre_pick", "visual_servo", PRE_PICK, "reached"),
        ("pick", "poke_grasp", {}, "grasped")]


@pytest.fixture(scope="module")
def picked(worlds: dict[str, Path]) -> Run:
    return Run(_chain(PICK), worlds["table"], 40.0)


# ---------------------------------------------------------------------- select_package
def test_select_package_picks_the_closest_package_and_publishes_it(picked: Run) -> None:
    signals = picked.last("pre_pick")
    assert signals["target.id"] == 11 and signals["target.destination"] == 21
    red = picked.adapter.package_bodies[0]
    assert signals["target.x"] == pytest.approx(red.position.x, abs=0.02)
    assert signals["target.z"] == pytest.approx(0.83, abs=0.02)


def test_select_package_never_selects_a_destination_marker(worlds: dict[str, Path]) -> None:
    # Near the shelf the slot markers are in view and the packages are not: nothing to pick.
    run = Run(_chain([("select", "select_package", {"groups": GROUPS, "timeout": "1 s"},
                       "selected")]), worlds["shelf"], 5.0)
    seen = {d["id"] for _, s in run.in_state("select") for d in s["camera.detections"]}
    assert seen & {21, 22, 23}, "the slot markers should be in view from there"
    assert run.final == "select_none_visible"
    t_end = run.in_state("select")[-1][0]
    assert t_end == pytest.approx(1.0, abs=0.05)  # it waited its timeout before giving up


def test_select_package_skips_placed_packages() -> None:
    """The placed rule on real detections: package 11's marker 3 cm from slot 21's label is
    placed, package 12 on the table is not, slot markers are never candidates."""
    def rec(marker: int, x: float, z: float, distance: float) -> dict[str, Any]:
        return {"id": marker, "x": x, "y": 0.0, "z": z, "yaw": 0.0, "distance": distance,
                "age": 0.0}

    table = destinations(GROUPS)
    on_slot = (rec(21, 3.0, 1.08, 0.5), rec(11, 3.03, 1.10, 0.45), rec(12, 1.14, 0.83, 1.2))
    chosen = select(on_slot, table, 0.15, 3.0)
    assert chosen is not None and chosen["id"] == 12
    assert select((rec(21, 3.0, 1.08, 0.4), rec(23, 3.0, 0.58, 0.5)), table, 0.15, 3.0) is None
    # Without its slot's marker in view, a package counts as not placed.
    assert select((rec(11, 3.03, 1.10, 0.45),), table, 0.15, 3.0)["id"] == 11  # type: ignore
    assert select((rec(12, 1.14, 0.83, 3.5),), table, 0.15, 3.0) is None  # too far
    with pytest.raises(ValueError, match="two place groups"):
        destinations([{"destination": 21, "packages": [11]},
                      {"destination": 22, "packages": [11]}])
    with pytest.raises(ValueError, match="both a package and a destination"):
        destinations([{"destination": 21, "packages": [22]},
                      {"destination": 22, "packages": [12]}])


# ---------------------------------------------------------------------- visual_servo
def test_visual_servo_reaches_and_holds_the_goal_relative_to_the_marker(
        worlds: dict[str, Path]) -> None:
    run = Run(_chain([("servo", "visual_servo", {"marker": 11}, "reached"),
                      ("hold", "visual_servo", {"marker": 11, "hold": True}, "reached")],
                     timeout_s=4.0), worlds["table"], 20.0)
    assert run.final == "timed_out"  # the hold ran until its after: edge
    marker = next(d for d in run.last("hold")["camera.detections"] if d["id"] == 11)
    goal = (marker["x"] - 0.6, marker["z"] + 0.35)
    for _, s in run.in_state("hold")[25:]:  # after its first half second
        assert math.hypot(s["pose.x"] - goal[0], s["pose.z"] - goal[1]) < 0.05
    assert run.entered["hold"] < 8.0


def test_visual_servo_follows_a_new_selection(worlds: dict[str, Path]) -> None:
    """The servo that starts in the tick select_package ends still reads the old target.id
    (published signals join the table from the next tick on); it must fly to the new one."""
    run = Run(_chain([
        ("first", "select_package", {"groups": [{"destination": 21, "packages": [11]}]},
         "selected"),
        ("to_first", "visual_servo", {}, "reached"),
        ("second", "select_package", {"groups": [{"destination": 22, "packages": [12]}]},
         "selected"),
        ("to_second", "visual_servo", {"x": "-0.9 m", "z": "0.45 m"}, "reached")]),
        worlds["table"], 30.0)
    assert run.final == "done"
    end = run.ticks[-1][2]
    assert end["target.id"] == 12
    green = next(d for d in end["camera.detections"] if d["id"] == 12)
    assert end["pose.x"] == pytest.approx(green["x"] - 0.9, abs=0.05)


def test_visual_servo_is_lost_when_the_marker_goes(worlds: dict[str, Path]) -> None:
    lost = Fault("marker_lost", 1.0, 10.0, {"marker": 11})
    run = Run(_chain([("servo", "visual_servo", {"marker": 11, "lost_after": "0.5 s"},
                       "reached")]), worlds["table"], 10.0, faults=(lost,))
    assert run.final == "servo_lost"
    assert run.ticks[-1][0] == pytest.approx(1.5, abs=0.15)


# ---------------------------------------------------------------------- poke_grasp
def test_the_pick_chains_to_a_real_grasp(picked: Run) -> None:
    """select_package -> visual_servo (pre-pick) -> poke_grasp -> grasped: the magnet holds
    the package (a pymunk joint), and it comes along when the vehicle moves."""
    assert picked.final == "done"
    gripper = picked.adapter.gripper
    assert gripper.attached and gripper.attached_body is picked.adapter.package_bodies[0]
    assert picked.ticks[-1][0] < 40.0
    pick_s = picked.ticks[-1][0] - picked.entered["pick"]
    assert pick_s < 8.0, pick_s
    # the poke went down onto the plate: the switch closed, the last 0.6 s without a break
    engaged = [s["gripper.engaged"] for t, s in picked.in_state("pick")
               if t >= picked.ticks[-1][0] - 0.58]
    assert engaged and all(engaged)


def test_poke_grasp_retries_when_the_magnet_does_not_hold(worlds: dict[str, Path]) -> None:
    run = Run(_chain(PICK), worlds["table"], 40.0, faults=(Fault("grasp_fails", 0.0),))
    assert run.final == "done"
    gripper = run.adapter.gripper
    assert gripper.attach_failures == 1 and gripper.attach_attempts >= 2
    assert gripper.attached
    # the switch closed on the failed attempt and opened again: a debounce alone would have
    # taken that first landing for a grasp
    switch = [s["gripper.engaged"] for _, s in run.in_state("pick")]
    rises = sum(1 for a, b in zip(switch, switch[1:], strict=False) if b and not a)
    assert rises >= 2


def test_poke_grasp_is_lost_without_the_marker(worlds: dict[str, Path]) -> None:
    chain = _chain([("pick", "poke_grasp", {"marker": 11, "lost_after": "0.5 s"}, "grasped")])
    # seen at first, so the approach starts; then the marker goes away for good
    run = Run(chain, worlds["table"], 30.0,
              faults=(Fault("marker_lost", 1.0, 30.0, {"marker": 11}),))
    assert run.final == "pick_lost"
    assert run.ticks[-1][0] == pytest.approx(1.5, abs=0.15)
    assert any(s["pose.x"] > 0.05 for _, s in run.in_state("pick"))  # it was on its way
    assert not run.adapter.gripper.attached


# ---------------------------------------------------------------------- place
@pytest.fixture(scope="module")
def placed(worlds: dict[str, Path]) -> Run:
    return Run(_chain([*PICK[:3], ("pick", "poke_grasp", {}, "grasped"),
                       ("lift", "waypoints", {"relative": True, "points": [{"z": "0.3 m"}]},
                        "reached"),
                       ("to_shelf", "goto", {"x": "2.0 m", "z": "1.45 m"}, "reached"),
                       ("place", "place", {}, "placed"),
                       ("back", "waypoints", {"relative": True, "points": [{"x": "-0.3 m"}]},
                        "reached")],
                      enter={"lift": [{"estimator": {"thrust_gain": "pickup"}}],
                             "to_shelf": [{"estimator": {"thrust_gain": "default"}}]}),
               worlds["table"], 60.0)


def test_place_puts_the_package_on_its_slot(placed: Run) -> None:
    assert placed.final == "done"
    adapter = placed.adapter
    assert not adapter.gripper.attached
    red = adapter.package_bodies[0]
    slot = next(s for s in adapter.world_model.shelf.slots if s.marker_id == 21)
    assert abs(red.position.x - slot.x_m) < slot.width_m / 2
    assert red.position.y == pytest.approx(slot.z_m + 0.04, abs=0.005)  # resting on the board
    assert abs(red.angle) < 0.05


def test_place_is_lost_without_the_slot_marker(worlds: dict[str, Path]) -> None:
    # nothing in the gripper here: drop_after keeps 'dropped' out of the way of 'lost'
    run = Run(_chain([("place", "place", {"marker": 21, "lost_after": "1 s",
                                          "drop_after": "5 s"}, "placed")]),
              worlds["shelf"], 10.0, faults=(Fault("marker_lost", 0.0, 10.0, {"marker": 21}),))
    assert run.final == "place_lost"
    assert run.ticks[-1][0] == pytest.approx(1.0, abs=0.1)


def test_place_does_not_place_a_package_it_does_not_hold(worlds: dict[str, Path]) -> None:
    """The switch open before the release: 'dropped' after drop_after, not 'placed'."""
    run = Run(_chain([("place", "place", {"marker": 21, "drop_after": "0.5 s"}, "placed")]),
              worlds["shelf"], 10.0)
    assert run.final == "place_dropped"
    assert run.ticks[-1][0] == pytest.approx(0.5, abs=0.05)


# ---------------------------------------------------------------------- the wall
WALL_CHAIN = [("track", "track_roi", {}, "tracked"),
              ("pre_place", "visual_servo", {"frame": "surface", "x": "-0.8 m",
                                             "z": "0.1 m"}, "reached"),
              ("track_again", "track_roi", {}, "tracked"),
              ("press", "press", {}, "contact"),
              ("check", "check_adhesion", {}, "adhered"),
              ("release", "release", {}, "released")]
WALL_ENTER = {"press": [{"estimator": {"thrust_gain": "freeze", "contact_force": "reset"}}],
              "check": [{"estimator": {"contact_force": "reset"}}],
              "release": [{"estimator": {"thrust_gain": "default"}}]}


@pytest.fixture(scope="module")
def sensor_placed(worlds: dict[str, Path]) -> Run:
    return Run(_chain(WALL_CHAIN, enter=WALL_ENTER), worlds["wall"], 40.0)


def test_track_roi_fits_the_wall(sensor_placed: Run) -> None:
    signals = sensor_placed.last("pre_place")
    wall = sensor_placed.adapter.world_model.wall
    assert signals["roi.x"] == pytest.approx(wall.x_m, abs=0.01)
    assert signals["roi.z"] == pytest.approx((wall.roi.z_min_m + wall.roi.z_max_m) / 2,
                                             abs=0.05)
    assert signals["roi.normal_x"] == pytest.approx(-1.0, abs=0.01)
    assert signals["roi.residual"] < 0.01
    assert signals["roi.distance"] > 2.0  # from where the vehicle started


def test_the_sensor_placement_chains_with_a_real_adhesive(sensor_placed: Run) -> None:
    """track_roi -> visual_servo (surface) -> press -> check_adhesion -> release: the payload
    sticks to the wall with the adhesive's own physics (threshold and dwell), the check
    feels it hold, and it is still stuck when the gripper lets go."""
    run = sensor_placed
    assert run.final == "done"
    adhesive = run.adapter.adhesive
    assert adhesive is not None and adhesive.stuck
    assert run.stuck_at_release is True
    # the press pressed for real: the wall's normal force beyond the payload's threshold,
    # and the estimate saw it (contact below -3 N for a second)
    threshold = run.adapter.world_model.wall.payload.force_threshold_n
    assert run.max_normal_force_n >= threshold
    pressing = [s["press.force"] for _, s in run.in_state("press") if "press.force" in s]
    assert min(pressing) < -3.0
    # the check felt the payload hold the vehicle back
    held = [s["check.force"] for _, s in run.in_state("release")[:1]]
    assert held and held[0] > 0.4


def test_check_adhesion_reads_the_pull_against_the_free_flight_baseline(
        worlds: dict[str, Path]) -> None:
    """Seed 28's IMU carries +0.58 deg of pitch bias: the contact-force estimate reads about
    -0.3 N along the wall's normal in free flight, which is most of what the check's pull
    shows. press measures that level on its way in and the check takes it off, so the stuck
    sensor reads as held back (without it the check timed out: detached, 4 s)."""
    run = Run(_chain(WALL_CHAIN, enter=WALL_ENTER), worlds["wall"], 40.0, seed=28)
    assert math.degrees(run.adapter.vehicle.attitude_bias_rad[1]) > 0.5
    assert run.final == "done"
    assert run.adapter.adhesive is not None and run.adapter.adhesive.stuck
    baselines = [s["press.baseline"] for _, s in run.in_state("check") if "press.baseline" in s]
    assert baselines and -0.5 < baselines[-1] < -0.15
    held = [s["check.force"] for _, s in run.in_state("release")[:1]]
    assert held and held[0] > 0.4


def test_check_adhesion_detaches_when_the_payload_does_not_stick(
        worlds: dict[str, Path]) -> None:
    run = Run(_chain(WALL_CHAIN[:5], enter=WALL_ENTER), worlds["wall_fails"], 40.0)
    assert run.final == "check_detached"
    assert run.adapter.adhesive is not None and not run.adapter.adhesive.stuck
    assert run.adapter.gripper.attached  # the payload came back with the vehicle


def test_track_roi_is_lost_without_a_surface(worlds: dict[str, Path]) -> None:
    run = Run(_chain([("track", "track_roi", {"timeout": "1 s"}, "tracked")]),
              worlds["table"], 5.0)
    assert run.final == "track_lost"


def test_retreat_backs_off_from_where_it_is(worlds: dict[str, Path]) -> None:
    run = Run(_chain([("retreat", "retreat", {"distance": "0.5 m"}, "done")]),
              worlds["shelf"], 15.0)
    assert run.final == "done"
    end = run.ticks[-1][2]
    assert end["pose.x"] == pytest.approx(2.2 - 0.5, abs=0.08)
    assert end["pose.z"] == pytest.approx(1.4, abs=0.08)


def test_retreat_diverges_when_pushed_off_its_reference(worlds: dict[str, Path]) -> None:
    push = Fault("external_force", 0.5, 10.0, {"x": 15.0})  # against the retreat
    run = Run(_chain([("retreat", "retreat", {"distance": "0.5 m", "max_error": "5 cm"},
                       "done")]), worlds["shelf"], 15.0, faults=(push,))
    assert run.final == "retreat_diverged"
    assert run.ticks[-1][0] < 5.0


# ---------------------------------------------------------------------- the mission
def test_the_visual_servo_mission_flies_to_success() -> None:
    result = compile_file(REPO / "missions" / "visual_servo.yaml")
    assert result.ok, [d.message for d in result.diagnostics]
    assert result.mission is not None
    adapter = SimAdapter(seed=0)
    states: list[str] = []

    def on_tick(t: float, state: str, signals: Any) -> None:
        if not states or states[-1] != state:
            states.append(state)

    summary = run_mission(result.mission, adapter, seed=0, until_s=60.0, on_tick=on_tick)
    assert summary.outcome is RunOutcome.SUCCESS and summary.final_state == "on_ground"
    assert states[:7] == ["landed", "arm_pre_takeoff_folding", "taking_off", "selecting",
                          "servoing", "holding", "returning"]


def test_release_lets_go_of_a_stuck_payload(sensor_placed: Run) -> None:
    assert not sensor_placed.adapter.gripper.attached
