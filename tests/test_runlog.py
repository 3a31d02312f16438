"""The run log: records flushed one by one, a reader that survives a killed writer, the header's
provenance, change-only observations and the telemetry rate."""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import pytest

from missionlang import __version__
from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.compiler import compile_file
from missionlang.ir import Mission
from missionlang.runlog import RunLogError, RunLogWriter, read_log
from missionlang.runner import ScheduledEvent, run_mission

REPO = Path(__file__).resolve().parent.parent
PREFLIGHT = REPO / "missions" / "preflight.yaml"


@pytest.fixture(scope="module")
def preflight() -> Mission:
    result = compile_file(PREFLIGHT)
    assert result.mission is not None
    return result.mission


def test_each_record_is_on_disk_when_write_returns(tmp_path: Path) -> None:
    path = tmp_path / "log.jsonl"
    writer = RunLogWriter(path)
    writer.write({"type": "header", "x": 1})
    assert path.read_text(encoding="utf-8") == '{"type":"header","x":1}\n'
    writer.write({"type": "obs", "t": 0.0, "signals": {"a": float("nan")}})
    assert path.read_text(encoding="utf-8").count("\n") == 2
    writer.close()
    assert writer.closed
    with pytest.raises(RunLogError):
        writer.write({"type": "obs"})


def test_reader_drops_a_truncated_last_line(tmp_path: Path) -> None:
    path = tmp_path / "log.jsonl"
    path.write_text('{"type":"header"}\n{"type":"obs","t":0.0,"signals":{}}\n{"type":"ob',
                    encoding="utf-8")
    data = read_log(path)
    assert data.truncated and not data.complete
    assert data.header == {"type": "header"}
    assert [r["type"] for r in data.records] == ["obs"]


def test_reader_refuses_damage_in_the_middle(tmp_path: Path) -> None:
    path = tmp_path / "log.jsonl"
    path.write_text('{"type":"header"}\n{"type":"ob\n{"type":"obs"}\n', encoding="utf-8")
    with pytest.raises(RunLogError, match=r"log.jsonl:2: not a JSON record"):
        read_log(path)
    path.write_text('{"type":"obs"}\n', encoding="utf-8")
    with pytest.raises(RunLogError, match="no header"):
        read_log(path)
    path.write_text('{"type":"header"}\n[1, 2]\n', encoding="utf-8")
    with pytest.raises(RunLogError, match=":2: a run-log record is a JSON object"):
        read_log(path)
    with pytest.raises(RunLogError, match="cannot read"):
        read_log(tmp_path / "missing.jsonl")


def test_non_finite_values_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "log.jsonl"
    with RunLogWriter(path) as w:
        w.write({"type": "header"})
        w.write({"type": "obs", "t": 0.0, "signals": {"z": float("nan"), "f": float("inf")}})
    (_, table), = read_log(path).observations()
    assert math.isnan(table["z"]) and table["f"] == math.inf


def test_header_has_the_provenance(preflight: Mission, tmp_path: Path,
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)  # mission.files are shown relative to where it was compiled
    mission = compile_file("missions/preflight.yaml", overrides={"settle": "1 s"}).mission
    assert mission is not None
    log = tmp_path / "run.jsonl"
    run_mission(mission, KinematicAdapter(seed=5, rate_hz=mission.rate_hz), seed=5,
                until_s=0.5, log_path=log)
    h = read_log(log).header
    assert h["missionlang"] == __version__ and h["log_format"] == 1
    assert h["mission"] == "missions/preflight.yaml"
    digest = hashlib.sha256(PREFLIGHT.read_bytes()).hexdigest()
    assert h["mission_sha256"] == digest
    lib = REPO / "missions" / "lib" / "platform_checks.yaml"
    assert h["files"] == [
        {"path": "missions/preflight.yaml", "sha256": digest},
        {"path": "missions/lib/platform_checks.yaml",
         "sha256": hashlib.sha256(lib.read_bytes()).hexdigest()}]
    plugins = {p["name"]: p for p in h["plugins"]}
    assert plugins["wait"]["kind"] == "behavior" and plugins["wait"]["package"] == "missionlang"
    assert plugins["kinematic"]["kind"] == "adapter"
    assert plugins["kinematic"]["version"] == __version__
    assert h["params"] == {"handover_timeout": 60.0, "min_battery": 60.0, "settle": 1.0}
    assert h["seed"] == 5 and h["adapter"] == "kinematic" and h["rate_hz"] == 50.0
    assert datetime.fromisoformat(h["started_wall"]).tzinfo is not None
    assert "pose.z" in {s["name"] for s in h["signals"]}
    assert "position_setpoint" in h["capabilities"]


def test_records_of_a_run(preflight: Mission, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    summary = run_mission(preflight, KinematicAdapter(rate_hz=50.0), until_s=3.0,
                          events_script=[ScheduledEvent(2.0, "go")], log_path=log)
    data = read_log(log)
    assert data.complete and not data.truncated
    obs = data.of_type("obs")
    assert len(obs) == summary.ticks == 101  # one per tick, t = 0 .. 2 s (go ends it)
    assert [o["t"] for o in obs[:3]] == [0.0, 0.02, 0.04]
    assert len(obs[0]["signals"]) > 20 and "arm.powered" not in obs[1]["signals"]
    assert obs[1]["signals"].keys() <= {"battery.percent", "battery.voltage"}
    telemetry = data.of_type("telemetry")
    assert [r["t"] for r in telemetry[:3]] == [0.0, 0.1, 0.2]  # default 10 Hz
    assert len(telemetry) == 21 and telemetry[0]["state"] == "waiting_for_handover"
    assert telemetry[0]["signals"]["pose.z"] == 0.0
    logs = data.of_type("log")
    assert logs[0] == {"type": "log", "t": 0.0, "state": "waiting_for_handover",
                       "text": "waiting for the pilot to switch to SDK mode"}
    events = data.of_type("event")
    assert events == [{"type": "event", "t": 2.0, "event": "go", "source": "script"}]
    outcomes = data.of_type("outcome")
    assert {"type": "outcome", "t": 1.5, "state": "settling", "outcome": "done"} in outcomes
    tr = data.transitions()[0]
    assert tr == {"type": "transition", "t": 1.0, "from": "waiting_for_handover",
                  "to": "settling", "trigger": "when", "transition": "waiting_for_handover#0",
                  "event": None, "outcome": None, "recovery": False, "retry_exhausted": False}
    assert data.end == {"type": "end", **summary.to_json()}
    # an outcome comes before the transition it enables
    types = [(r["type"], r["t"]) for r in data.records if r.get("t") == 1.5]
    assert types.index(("outcome", 1.5)) < types.index(("transition", 1.5))


def test_telemetry_rate_is_configurable(preflight: Mission, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    run_mission(preflight, KinematicAdapter(), until_s=1.0, log_path=log, telemetry_hz=0)
    assert read_log(log).of_type("telemetry") == []
    run_mission(preflight, KinematicAdapter(), until_s=1.0, log_path=log, telemetry_hz=2.0)
    assert [r["t"] for r in read_log(log).of_type("telemetry")] == [0.0, 0.5, 1.0]
    run_mission(preflight, KinematicAdapter(), until_s=0.1, log_path=log, telemetry_hz=500.0)
    assert len(read_log(log).of_type("telemetry")) == 6  # at most one per tick


def _popen(*args: str) -> subprocess.Popen[str]:
    # SIGINT back to its default in the child: a shell may have started us with it ignored,
    # and a child inherits that.
    return subprocess.Popen(
        [sys.executable, "-m", "missionlang", "run", *args], cwd=REPO, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for_lines(path: Path, n: int, proc: subprocess.Popen[str]) -> None:
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        if path.exists() and path.read_text(encoding="utf-8").count("\n") >= n:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended early: {proc.communicate()}")
        time.sleep(0.02)
    proc.kill()
    raise AssertionError("the run log did not grow")


def test_a_killed_run_leaves_a_valid_prefix(tmp_path: Path) -> None:
    log = tmp_path / "killed.jsonl"
    proc = _popen("missions/preflight.yaml", "--realtime", "--log", str(log))
    try:
        _wait_for_lines(log, 2, proc)
        time.sleep(0.8)  # about 40 ticks in
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    data = read_log(log)
    assert data.header["mission"] == "missions/preflight.yaml"
    assert not data.complete
    assert len(data.of_type("obs")) >= 20
    ts = [r["t"] for r in data.of_type("obs")]
    assert ts == sorted(ts) and ts[0] == 0.0
    for line in log.read_text(encoding="utf-8").splitlines()[:-1]:
        assert isinstance(json.loads(line), dict)


def test_ctrl_c_stops_cleanly_with_exit_130(tmp_path: Path) -> None:
    log = tmp_path / "int.jsonl"
    summary_path = tmp_path / "summary.json"
    proc = _popen("missions/preflight.yaml", "--realtime", "--log", str(log),
                  "--summary-json", str(summary_path))
    try:
        _wait_for_lines(log, 3, proc)
        time.sleep(0.2)
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert out.startswith("interrupted: interrupted (Ctrl-C)")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    assert summary["outcome"] == "interrupted"
    assert summary["ticks"] >= 1 and summary["final_state"]
    data = read_log(log)
    assert data.complete and data.end is not None
    assert data.end["outcome"] == "interrupted"


def _strict(line: str) -> object:
    """json.loads that refuses NaN and Infinity, as jq and JavaScript's JSON.parse do."""
    def refuse(name: str) -> object:
        raise ValueError(f"not JSON: {name}")
    return json.loads(line, parse_constant=refuse)


def test_every_line_is_strict_json_with_the_non_finite_values_marked(tmp_path: Path) -> None:
    import numpy as np

    path = tmp_path / "log.jsonl"
    record = {"type": "obs", "t": 1.0, "signals": {
        "imu.accel": [0.0, float("nan"), -float("inf")], "a/b~c": float("inf"),
        "arr": np.array([1.0, np.nan]), "ok": 2.5, "f32": np.float32("nan")}}
    with RunLogWriter(path) as w:
        w.write({"type": "header"})
        w.write(record)
    lines = path.read_text(encoding="utf-8").splitlines()
    obs = _strict(lines[1])
    assert isinstance(obs, dict)
    assert obs["signals"]["imu.accel"] == [0.0, None, None] and obs["signals"]["ok"] == 2.5
    assert obs["nonfinite"] == {"/signals/imu.accel/1": "NaN",
                                "/signals/imu.accel/2": "-Infinity",
                                "/signals/a~1b~0c": "Infinity", "/signals/arr/1": "NaN",
                                "/signals/f32": "NaN"}
    back = read_log(path).records[0]
    assert "nonfinite" not in back
    accel = back["signals"]["imu.accel"]
    assert accel[0] == 0.0 and math.isnan(accel[1]) and accel[2] == -math.inf
    assert back["signals"]["a/b~c"] == math.inf and math.isnan(back["signals"]["arr"][1])
    assert math.isnan(back["signals"]["f32"])


def test_a_finite_record_has_no_marks_and_a_null_stays_null(tmp_path: Path) -> None:
    path = tmp_path / "log.jsonl"
    with RunLogWriter(path) as w:
        w.write({"type": "header"})
        w.write({"type": "obs", "t": 0.0, "signals": {"x": None, "y": 1.0}})
    assert '"nonfinite"' not in path.read_text(encoding="utf-8")
    assert read_log(path).records[0]["signals"] == {"x": None, "y": 1.0}
