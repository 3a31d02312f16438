"""Success only when verified: the sim's ground truth of the task (packages resting on their
slots, the sensor stuck on the wall) and the campaign's false successes — a mission that says
success with the task not done is reported and not counted end-to-end."""

from __future__ import annotations

from pathlib import Path

from missionlang.adapters.sim import SimAdapter
from missionlang.campaign.metrics import trial_metrics, truth_agrees
from missionlang.campaign.stats import summarize
from missionlang.campaign.trials import make_specs, run_trial
from missionlang.compiler import compile_file

REPO = Path(__file__).resolve().parent.parent

# Says success at once: nothing pressed. It has a press state (never entered), so the sensor
# is its task and the ground truth judges it (a mission that presses nothing is not).
LIAR = """missionlang: 1
name: liar
rate: 50 Hz
adapter: sim
world: {world}
initial: done
states:
  done: {{final: success}}
  pressing:
    behavior: press
    transitions:
      - outcome: contact
        to: done
"""


def test_truth_at_the_start_of_each_world() -> None:
    pick = SimAdapter()  # the default world: three packages on the table
    assert pick.task_truth() == {"packages": 3, "packages_on_slots": 0}
    wall = SimAdapter(world=REPO / "missions" / "worlds" / "wall_sensor.yaml")
    assert wall.task_truth() == {"sensor_on_wall": False}  # still in the gripper


def test_truth_after_a_nominal_pick_place() -> None:
    mission = compile_file(REPO / "missions" / "pick_place.yaml").mission
    assert mission is not None
    from missionlang.runner import run_mission

    adapter = SimAdapter(rate_hz=mission.rate_hz)
    summary = run_mission(mission, adapter)
    assert summary.outcome.value == "success"
    assert adapter.task_truth() == {"packages": 3, "packages_on_slots": 3}


def test_truth_agrees() -> None:
    assert truth_agrees({}) and truth_agrees(None)
    assert truth_agrees({"packages": 3, "packages_on_slots": 3})
    assert not truth_agrees({"packages": 3, "packages_on_slots": 2})
    assert not truth_agrees({"sensor_on_wall": False})
    assert truth_agrees({"sensor_on_wall": True})


def test_a_success_the_truth_does_not_confirm_is_a_false_success() -> None:
    m = trial_metrics([], [], outcome="success", truth={"sensor_on_wall": False})
    assert m.false_success and not m.end_to_end
    m = trial_metrics([], [], outcome="success", truth={"sensor_on_wall": True})
    assert not m.false_success and m.end_to_end
    m = trial_metrics([], [], outcome="failure", truth={"sensor_on_wall": False})
    assert not m.false_success and not m.end_to_end  # an honest failure


def test_a_lying_mission_in_a_campaign(tmp_path: Path) -> None:
    world = tmp_path / "wall.yaml"
    world.write_text((REPO / "missions" / "worlds" / "wall_sensor.yaml").read_text())
    path = tmp_path / "liar.yaml"
    path.write_text(LIAR.format(world="wall.yaml"))
    [spec] = make_specs(path, trials=1, seed=0)
    record = run_trial(spec)
    assert record["outcome"] == "success", record
    assert record["metrics"]["false_success"] is True
    assert record["metrics"]["end_to_end"] is False
    assert summarize([record])["false_successes"] == 1


def test_the_truth_judges_only_the_missions_own_task() -> None:
    """A mission that places nothing is not judged by the packages of its world (a hover_land
    campaign in the shelf world counted every success as false before), one that presses no
    sensor not by the wall."""
    from missionlang.adapters.base import truth_for

    world = {"packages": 3, "packages_on_slots": 0, "sensor_on_wall": False}
    assert truth_for({"takeoff", "hover", "land"}, world) == {}
    assert truth_for({"place", "goto"}, world) == {"packages": 3, "packages_on_slots": 0}
    assert truth_for({"press"}, world) == {"sensor_on_wall": False}


def test_a_hover_campaign_in_the_shelf_world_succeeds_end_to_end() -> None:
    from missionlang.campaign.trials import make_specs, run_trial

    spec = make_specs(REPO / "missions" / "hover_land.yaml", trials=1, seed=0)[0]
    record = run_trial(spec)
    assert record["outcome"] == "success"
    assert record["metrics"]["end_to_end"] is True and record["metrics"]["truth"] == {}
