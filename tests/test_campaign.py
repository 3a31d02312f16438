"""``missionlang campaign``: the metric definitions on synthetic runs, the statistics against
published values, the trials on the sim (W=1 against W=2 and dask), the report and the CLI's
bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from missionlang.campaign.metrics import (
    MetricConfig,
    Sample,
    entries,
    package_picks,
    placements,
    tracking_errors,
    trial_metrics,
)
from missionlang.campaign.report import markdown, to_json, write_report
from missionlang.campaign.stats import newcombe_difference, summarize, wilson
from missionlang.campaign.trials import Progress, make_specs, run_local, run_trial
from missionlang.cli.app import app

REPO = Path(__file__).resolve().parent.parent


def tr(t: float, src: str, dst: str) -> dict[str, Any]:
    return {"t": t, "from": src, "to": dst, "trigger": "outcome", "recovery": False}


# ---------------------------------------------------------------------- metrics
def pick_place_run(*, fail_last: bool = False) -> list[dict[str, Any]]:
    """Two packages: the first picked at the second attempt, the second at once (or never)."""
    run = [tr(1.0, "landed", "arm_pre_takeoff_folding"), tr(2.0, "arm_pre_takeoff_folding",
                                                            "taking_off"),
           tr(5.0, "taking_off", "hovering"), tr(6.0, "hovering", "waiting_for_pick"),
           tr(7.0, "waiting_for_pick", "pre_pick"), tr(9.0, "pre_pick", "pick"),
           tr(11.0, "pick", "reset_visual_servoing"),
           tr(12.0, "reset_visual_servoing", "waiting_for_pick"),
           tr(13.0, "waiting_for_pick", "pre_pick"), tr(15.0, "pre_pick", "pick"),
           tr(17.5, "pick", "reaching_post_pick_waypoint"),
           tr(19.0, "reaching_post_pick_waypoint", "pre_place"), tr(21.0, "pre_place", "place"),
           tr(23.0, "place", "reaching_post_place_waypoint"),
           tr(25.0, "reaching_post_place_waypoint", "waiting_for_pick"),
           tr(26.0, "waiting_for_pick", "pre_pick"), tr(28.0, "pre_pick", "pick")]
    if fail_last:
        return [*run, tr(31.0, "pick", "hovering")]
    return [*run, tr(32.5, "pick", "reaching_post_pick_waypoint"),
            tr(34.0, "reaching_post_pick_waypoint", "pre_place"),
            tr(36.0, "pre_place", "place"), tr(38.0, "place", "reaching_post_place_waypoint"),
            tr(40.0, "reaching_post_place_waypoint", "arm_pre_landing_folding"),
            tr(41.0, "arm_pre_landing_folding", "landing"), tr(45.0, "landing", "landed")]


def test_picks_count_retries_within_a_package_and_time_from_its_first_entry() -> None:
    picks = package_picks(pick_place_run(), MetricConfig())
    assert [(p.start_s, p.attempts, p.done_s) for p in picks] == [(7.0, 2, 17.5),
                                                                  (26.0, 1, 32.5)]
    assert [p.time_s for p in picks] == [10.5, 6.5]
    assert placements(pick_place_run(), MetricConfig()) == 2


def test_a_pick_open_at_the_end_failed_and_end_to_end_needs_every_package() -> None:
    run = pick_place_run(fail_last=True)
    m = trial_metrics(run, [], outcome="timeout", packages=2)
    assert (m.attempted, m.picked, m.placed, m.end_to_end) == (2, 1, 1, False)
    assert m.picks[-1].time_s is None and not m.picks[-1].picked
    ok = trial_metrics(pick_place_run(), [], outcome="success", packages=2)
    assert (ok.picked, ok.placed, ok.end_to_end) == (2, 2, True)
    assert not trial_metrics(pick_place_run(), [], outcome="success", packages=3).end_to_end
    assert not trial_metrics(pick_place_run(), [], outcome="failure", packages=2).end_to_end
    # a mission that picks nothing: success alone counts
    assert trial_metrics([tr(1.0, "a", "done")], [], outcome="success").end_to_end


def test_state_names_come_from_the_config_and_nested_names_match_by_path() -> None:
    run = [tr(1.0, "idle", "job.approach"), tr(2.0, "job.approach", "job.approach.fine"),
           tr(3.0, "job.approach.fine", "job.grab"), tr(4.5, "job.grab", "job.lift")]
    assert entries(run, "approach") == [1.0]  # a move between its children is no entry
    picks = package_picks(run, MetricConfig(pick_start="approach", pick_done="lift"))
    assert [(p.attempts, p.time_s) for p in picks] == [(1, 3.5)]
    assert package_picks(run, MetricConfig()) == ()


def test_tracking_errors_prefer_the_error_signals_and_say_their_source() -> None:
    samples = [Sample(0.0, "hover", {"flight.error.x": 0.02, "flight.error.z": -0.01,
                                     "flight.error.yaw": 2 * math.pi - 0.03,
                                     "flight.error.speed": 0.05, "flight.reference.x": 9.0,
                                     "pose.x": 0.0}),
               Sample(0.02, "hover", {"flight.error.x": -0.04, "flight.error.z": 0.03,
                                      "flight.error.yaw": 0.01, "flight.error.speed": 0.01}),
               Sample(0.04, "landed", {"flight.error.x": 5.0})]  # not flying: left out
    t = tracking_errors(samples, {"hover"})
    assert t.source == "flight.error" and t.ticks == 2
    assert t.x_m == pytest.approx(0.03) and t.z_m == pytest.approx(0.02)
    assert t.yaw_rad == pytest.approx(0.02) and t.velocity_m_s == pytest.approx(0.03)


def test_tracking_errors_from_the_reference_then_tracking_error_then_none() -> None:
    ref = [Sample(0.0, "goto", {"flight.reference.x": 1.0, "pose.x": 0.9,
                                "flight.reference.z": 1.0, "pose.z": 1.2,
                                "flight.reference.yaw": math.pi - 0.01, "pose.yaw": -math.pi,
                                "flight.reference.velocity.x": 0.3, "velocity.x": 0.0,
                                "flight.reference.velocity.z": 0.4, "velocity.z": 0.0,
                                "tracking.error": 7.0})]
    t = tracking_errors(ref, None)
    assert t.source == "flight.reference"
    assert (t.x_m, t.z_m) == (pytest.approx(0.1), pytest.approx(0.2))
    assert t.yaw_rad == pytest.approx(0.01)  # wrapped, not 2 pi - 0.01
    assert t.velocity_m_s == pytest.approx(0.5) and t.norm_m is None
    norm = tracking_errors([Sample(0.0, "goto", {"tracking.error": 0.04}),
                            Sample(0.1, "goto", {"tracking.error": 0.02})], None)
    assert (norm.source, norm.x_m, norm.norm_m) == ("tracking.error", None,
                                                    pytest.approx(0.03))
    # the sim's idle position loop reports exactly 0: that is no measurement
    idle = tracking_errors([Sample(0.0, "goto", {"tracking.error": 0.0})], None)
    assert (idle.source, idle.norm_m) == ("none", None)
    nan = tracking_errors([Sample(0.0, "goto", {"flight.error.x": math.nan})], None)
    assert nan.source == "none"


# ---------------------------------------------------------------------- statistics
@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    # Newcombe (1998), Statistics in Medicine 17:857, Table I, method 3 (Wilson score)
    (81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
])
def test_wilson_matches_published_values(k: int, n: int, lo: float, hi: float) -> None:
    got = wilson(k, n)
    assert got == (pytest.approx(lo, abs=5e-5), pytest.approx(hi, abs=5e-5))


def test_wilson_matches_scipy_and_newcombe_difference() -> None:
    from scipy.stats import binomtest

    for k, n in ((91, 101), (85, 101), (3, 7), (10, 10)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert wilson(k, n) == (pytest.approx(ci.low, abs=1e-9), pytest.approx(ci.high,
                                                                                abs=1e-9))
    # Newcombe (1998), Statistics in Medicine 17:873, Table II example (a), method 10
    d, lo, hi = newcombe_difference(56, 70, 48, 80)
    assert (d, lo, hi) == (pytest.approx(0.2), pytest.approx(0.0524, abs=5e-5),
                           pytest.approx(0.3339, abs=5e-5))
    assert wilson(10, 10)[1] == 1.0 and wilson(0, 7)[0] == 0.0  # exact, whatever rounding
    assert all(math.isnan(x) for x in wilson(0, 0))
    with pytest.raises(ValueError):
        wilson(3, 2)


def record(index: int, run: list[dict[str, Any]], outcome: str, packages: int,
           x_err: float) -> dict[str, Any]:
    samples = [Sample(0.0, "hover", {"flight.error.x": x_err, "flight.error.z": 0.01})]
    m = trial_metrics(run, samples, outcome=outcome, packages=packages)
    return {"index": index, "seed": 10 + index, "outcome": outcome, "final_state": "landed",
            "reason": "", "sim_time_s": 45.0, "ticks": 2251, "faults": 0, "error": None,
            "wall_time_s": 0.5, "metrics": m.to_json()}


def test_summary_pools_trials_and_the_json_has_the_required_keys(tmp_path: Path) -> None:
    records = [record(0, pick_place_run(), "success", 2, 0.02),
               record(1, pick_place_run(fail_last=True), "timeout", 2, 0.04)]
    s = summarize(records)
    assert (s["pick"]["k"], s["pick"]["n"]) == (3, 4) and s["retries"] == 2
    assert (s["end_to_end"]["k"], s["end_to_end"]["n"]) == (1, 2)
    assert s["pick_time_s"] == {"min": 6.5, "mean": pytest.approx(27.5 / 3), "max": 10.5,
                                "n": 3}
    assert s["mae_m"]["x"] == pytest.approx(0.03) and s["mae_source"] == "flight.error"
    result = {"mission": "missions/pick_place.yaml", "records": records, "summary": s,
              "seed": 10, "workers": 2, "executor": "local processes", "wall_time_s": 1.5,
              "config": MetricConfig().to_json(), "until_s": 300.0, "world": None,
              "overrides": {}, "requested": 2, "interrupted": False}
    doc = to_json(result)
    assert {"trials", "pick_success_rate", "end_to_end_success_rate", "pick_time_s", "mae_m",
            "mae_yaw_rad", "wall_time_s"} <= set(doc)
    assert doc["trials"] == 2 and doc["pick_success_rate"] == 0.75
    assert set(doc["pick_time_s"]) == {"min", "mean", "max"} and set(doc["mae_m"]) == {"x",
                                                                                       "z"}
    assert doc["intervals"]["pick_success_rate"] == list(wilson(3, 4))
    assert len(doc["per_trial"]) == 2
    json.dumps(doc, allow_nan=False)  # no NaN leaks into the JSON
    assert doc["counts"]["chance_faults"] == {}
    # the world's chance faults are summed over the trials and stated under the table
    records[0]["chance_faults"] = {"attach_attempts": 3, "attach_failures": 1,
                                   "frames_dropped": 2, "marker_dropouts": 0}
    records[1]["chance_faults"] = {"attach_attempts": 4, "attach_failures": 0,
                                   "frames_dropped": 1, "marker_dropouts": 5}
    s = result["summary"] = summarize(records)
    assert s["chance_faults"] == {"attach_attempts": 7, "attach_failures": 1,
                                  "frames_dropped": 3, "marker_dropouts": 5}
    text = markdown(result, result)
    assert ("Chance faults the world injected in pick_place.yaml: attach failed 1 of 7 "
            "attempts, camera frames dropped 3, marker drop-outs (1 s each) 5.") in text
    assert "| Pick success rate | 75.0 % (3/4)" in text and "91/101" in text
    assert "+0.0 pp" in text and "## Trials of pick_place.yaml" in text
    written = write_report(tmp_path / "r", result, result)
    assert [p.name for p in written] == ["report.md", "campaign.json", "pick_times.png",
                                         "rates.png"]
    assert all(p.stat().st_size > 0 for p in written)
    assert (tmp_path / "r" / "pick_times.png").read_bytes()[:4] == b"\x89PNG"
    # every rate 100 %: the interval's top is the rate itself (no negative error bar)
    perfect = [record(i, pick_place_run(), "success", 2, 0.02) for i in range(3)]
    assert write_report(tmp_path / "p", {**result, "records": perfect,
                                         "summary": summarize(perfect)})[-1].is_file()


def test_progress_writes_one_line_per_tenth_off_a_terminal() -> None:
    import io

    stream = io.StringIO()
    progress = Progress(20, stream, label="m.yaml")
    for _ in range(20):
        progress.update({"metrics": {"end_to_end": True}})
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("m.yaml [" + "#" * 30 + "] 20/20")
    assert "end-to-end ok 20" in lines[-1]


# ---------------------------------------------------------------------- trials on the sim
PICK_MISSION = """\
missionlang: 1
name: tmp_pick
rate: 50 Hz
adapter: sim
initial: landed
states:
  landed:
    transitions:
      - {after: 0.1 s, to: pre_pick}
  pre_pick:
    behavior: wait
    with: {duration: 0.3 s}
    transitions:
      - {outcome: done, to: pick}
  pick:
    transitions:
      - {when: pose.x > 0 m, to: reaching_post_pick_waypoint}
      - {after: 0.2 s, to: reset_visual_servoing}
  reset_visual_servoing:
    transitions:
      - after: 0.1 s
        to: pre_pick
        retry: {max: 2, then: hovering}
  reaching_post_pick_waypoint:
    transitions:
      - {after: 0.1 s, to: place}
  place:
    transitions:
      - {after: 0.1 s, to: reaching_post_place_waypoint}
  reaching_post_place_waypoint:
    transitions:
      - {after: 0.1 s, to: done}
  done:
    final: success
  hovering:
    final: failure
"""


@pytest.fixture(scope="module")
def pick_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A mission that picks when the vehicle starts at x > 0, and a one-package world whose
    start x is drawn from the seed."""
    folder = tmp_path_factory.mktemp("campaign")
    world = (REPO / "missions/worlds/table_shelf.yaml").read_text(encoding="utf-8")
    head, rest = world.split("packages:", 1)
    _, tail = rest.split("  - name: green", 1)
    first = rest.split("  - name: green", 1)[0]
    tail = tail.split("shelf:", 1)[1]
    world = (head.replace("start: {x: 0 m,", "start: {x: {uniform: [-0.5 m, 0.5 m]},")
             + "packages:" + first + "shelf:" + tail)
    (folder / "world.yaml").write_text(world, encoding="utf-8")
    mission = folder / "pick.yaml"
    mission.write_text(PICK_MISSION, encoding="utf-8")
    return mission, folder / "world.yaml"


def strip(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in records]


def test_trials_are_the_same_for_one_and_two_workers(pick_files: tuple[Path, Path]) -> None:
    mission, world = pick_files
    specs = make_specs(mission, trials=6, seed=3, world=world, until_s=30.0)
    one = run_local(specs, 1)
    two = run_local(specs, 2)
    assert strip(one) == strip(two)
    assert [r["seed"] for r in one] == list(range(3, 9))
    outcomes = {r["outcome"] for r in one}
    assert outcomes == {"success", "failure"}, "the seeds should draw both sides of x = 0"
    for r in one:
        m = r["metrics"]
        assert m["packages"] == 1 and m["packages_attempted"] == 1
        if r["outcome"] == "success":
            # The scripted mission says success, but nothing moved the package: the sim's
            # ground truth makes it a false success, not end-to-end.
            assert m["packages_placed"] == 1 and m["false_success"]
            assert m["truth"] == {"packages": 1, "packages_on_slots": 0}
            assert not m["end_to_end"] and m["picks"][0]["attempts"] == 1
            assert m["picks"][0]["time_s"] == pytest.approx(0.3, abs=0.03)
        else:  # two retries, then the budget is spent
            assert not m["end_to_end"] and m["picks"][0]["attempts"] == 3


def test_a_broken_trial_is_a_record_not_a_crash(tmp_path: Path) -> None:
    spec = make_specs(tmp_path / "missing.yaml", trials=1, seed=0)[0]
    r = run_trial(spec)
    assert r["outcome"] == "error" and "missing.yaml" in r["error"]


def test_dask_runs_the_same_trials(pick_files: tuple[Path, Path], tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    from dask.distributed import LocalCluster

    from missionlang.campaign.trials import run_dask

    mission, world = pick_files
    specs = make_specs(mission, trials=3, seed=3, world=world, until_s=30.0)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        records = run_dask(specs, cluster.scheduler_address)
        res = invoke("campaign", str(mission), "--trials", "3", "--seed", "3", "--world",
                     str(world), "--until", "30 s", "--dask", cluster.scheduler_address,
                     "--json", str(tmp_path / "d.json"), "-q")
    assert strip(records) == strip(run_local(specs, 1))
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "d.json").read_text(encoding="utf-8"))
    assert strip(doc["per_trial"]) == strip(records)
    assert doc["executor"].startswith("dask at inproc://")
    res = invoke("campaign", str(mission), "--dask", "nonsense://x")
    assert res.exit_code == 1 and "unknown address scheme 'nonsense'" in res.output


# ---------------------------------------------------------------------- the command
def invoke(*args: str) -> Any:
    return CliRunner().invoke(app, list(args))


def test_campaign_command_writes_the_report_and_compares(pick_files: tuple[Path, Path],
                                                         tmp_path: Path) -> None:
    mission, world = pick_files
    hover = REPO / "missions/hover_land.yaml"
    out = tmp_path / "rep"
    res = invoke("campaign", str(mission), "--trials", "3", "--seed", "3", "--world",
                 str(world), "--until", "20 s", "--report", str(out), "--json",
                 str(tmp_path / "c.json"), "--compare", str(mission))
    assert res.exit_code == 0, res.output
    assert "| Pick success rate |" in res.output and "difference" in res.output
    doc = json.loads((tmp_path / "c.json").read_text(encoding="utf-8"))
    assert doc["trials"] == 3 and doc["compare"]["trials"] == 3
    assert doc["difference"]["end_to_end_success_rate"]["difference"] == 0.0
    assert doc["difference"]["end_to_end_paired"]["only_mission"] == 0
    assert doc["metric_config"]["pick_start"] == "pre_pick"
    assert set(doc["per_trial"][0]["chance_faults"]) >= {"attach_attempts", "attach_failures"}
    assert "| 2 | 5 |" in (out / "report.md").read_text(encoding="utf-8")
    # the state names are options
    res = invoke("campaign", str(hover), "--trials", "1", "--set", "hover_time=0.5 s",
                 "--pick-start", "hovering", "--pick-done", "landing", "-q", "--json",
                 str(tmp_path / "h.json"))
    assert res.exit_code == 0, res.output
    h = json.loads((tmp_path / "h.json").read_text(encoding="utf-8"))
    assert h["counts"]["packages_attempted"] == 1 and h["pick_success_rate"] == 1.0
    assert 0.4 < h["pick_time_s"]["mean"] < 1.0


@pytest.mark.parametrize(("args", "message"), [
    (["nope.yaml"], "no such mission file: nope.yaml"),
    (["{hover}", "--trials", "0"], "--trials must be at least 1, got 0"),
    (["{hover}", "--trials", "-3"], "--trials must be at least 1, got -3"),
    (["{hover}", "--trials", "many"], "--trials must be a whole number"),
    (["{hover}", "--workers", "0"], "--workers must be at least 1"),
    (["{hover}", "--set", "hover_time"], "--set expects NAME=VALUE, got 'hover_time'"),
    (["{hover}", "--until", "soon"], "--until 'soon' is not a duration"),
    (["{hover}", "--pick-start", "pre_pik"], "--pick-start 'pre_pik'"),
    (["{hover}", "--json", "/no/such/dir/c.json"], "--json: no such folder: /no/such/dir"),
    (["{hover}", "--report", "{file}"], "is a file, not a folder"),
    (["{hover}", "--compare", "other.yaml"], "no such mission file: other.yaml (--compare)"),
])
def test_bad_input_is_one_line_and_exit_1(args: list[str], message: str,
                                          tmp_path: Path) -> None:
    a_file = tmp_path / "f.txt"
    a_file.write_text("x", encoding="utf-8")
    hover = str(REPO / "missions/hover_land.yaml")
    res = invoke("campaign", *[a.format(hover=hover, file=a_file) for a in args])
    assert res.exit_code == 1, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("missionlang campaign: ")
    assert message in lines[0] and "(hint: " in lines[0]
    assert "Traceback" not in res.output


def test_an_unwritable_report_folder_is_refused_before_running(tmp_path: Path) -> None:
    a_file = tmp_path / "f.txt"
    a_file.write_text("x", encoding="utf-8")
    res = invoke("campaign", str(REPO / "missions/hover_land.yaml"), "--report",
                 str(a_file / "sub"))
    assert res.exit_code == 1 and "--report: cannot create" in res.output
    assert "hover_land.yaml [" not in res.output  # no trial ran


def test_a_mission_with_problems_prints_them_and_exits_1(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("missionlang: 1\nname: bad\ninitial: nowhere\nstates: {}\n",
                   encoding="utf-8")
    res = invoke("campaign", str(bad))
    assert res.exit_code == 1
    assert res.output.rstrip().splitlines()[-1].startswith(
        f"missionlang campaign: {bad} has ")


def test_an_edited_mission_compiles_again_in_a_long_lived_worker(tmp_path: Path) -> None:
    mission = tmp_path / "m.yaml"
    text = ("missionlang: 1\nname: m\nadapter: sim\ninitial: a\nstates:\n  a:\n"
            "    transitions:\n      - {after: AFTER, to: b}\n  b:\n    final: success\n")
    mission.write_text(text.replace("AFTER", "0.1 s"), encoding="utf-8")
    spec = make_specs(mission, trials=1, seed=0)[0]
    assert run_trial(spec)["sim_time_s"] == pytest.approx(0.1)
    mission.write_text(text.replace("AFTER", "0.36 s"), encoding="utf-8")
    assert run_trial(spec)["sim_time_s"] == pytest.approx(0.36)


def test_the_report_says_which_transitions_the_trials_ran(tmp_path: Path) -> None:
    from missionlang.campaign.report import campaign_result, markdown, to_json

    mission = str(Path(__file__).resolve().parents[1] / "missions" / "hover_land.yaml")
    records = [record(0, [], "success", 0, 0.01)
               | {"fired": ["landed#0", "hovering#0", "no_such#9"]}]
    result = campaign_result(mission=mission, records=records, seed=0, workers=1,
                             executor="local", wall_time_s=0.0, config={}, until_s=1.0,
                             world=None, overrides={}, requested=1)
    cover = result["coverage"]
    assert cover is not None and cover["edges_covered"] == 2
    detail = {e["id"]: e["count"] for e in cover["edges_detail"]}
    assert detail["landed#0"] == 1 and detail["landed#1"] == 0
    assert "## Transition coverage of hover_land" in markdown(result)
    assert to_json(result)["coverage"]["edges_covered"] == 2
