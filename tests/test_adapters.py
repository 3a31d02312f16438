"""Adapters: the registry (entry points, broken plugins named), the kinematic test double and
the replay adapter, each exercised directly through the Adapter interface."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from missionlang.adapters import (
    ADAPTER_GROUP,
    DEFAULT_ADAPTER,
    Adapter,
    AdapterError,
    adapters,
    choose_adapter,
)
from missionlang.adapters.base import INTERPRETER_SIGNALS, CommandRejected, check_adapter_class
from missionlang.adapters.kinematic import COMMANDS, KinematicAdapter, KinematicConfig
from missionlang.adapters.replay import ReplayAdapter
from missionlang.compiler import compile_file
from missionlang.registry import PluginLoadError, Registry, UnknownPlugin
from missionlang.runlog import RunLogWriter, read_log
from missionlang.runner import ScheduledEvent, run_mission
from missionlang.signals import STANDARD_SIGNALS, SignalType

REPO = Path(__file__).resolve().parent.parent
DT = 0.02


def _fly(adapter: KinematicAdapter, commands: dict[str, object], seconds: float,
         start: float = 0.0) -> list[dict[str, object]]:
    """Command once at ``start``, then observe every tick for ``seconds``."""
    adapter.command(start, commands)
    out = []
    k0 = round(start / DT)
    for k in range(k0 + 1, k0 + round(seconds / DT) + 1):
        out.append(dict(adapter.observe(k * DT)))
    return out


# ---------------------------------------------------------------------- registry
def test_builtin_adapters_are_entry_points() -> None:
    reg = adapters()
    assert {"kinematic", "replay"} <= set(reg.names())
    for name in ("kinematic", "replay"):
        entry = reg.entry(name)
        assert entry is not None and entry.package == "missionlang"
    assert reg.get("kinematic") is KinematicAdapter
    assert reg.get("replay") is ReplayAdapter
    assert DEFAULT_ADAPTER in reg


def test_unknown_adapter_has_did_you_mean() -> None:
    with pytest.raises(UnknownPlugin) as info:
        adapters().get("kinematc")
    assert info.value.hint is not None and "did you mean 'kinematic'?" in info.value.hint


@pytest.fixture
def broken_dist(tmp_path: Path) -> Path:
    """A real installed distribution (dist-info on sys.path) whose adapter fails to import."""
    info = tmp_path / "broken_adapters-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-adapters\n"
                                   "Version: 0.1\n", encoding="utf-8")
    (info / "entry_points.txt").write_text(
        f"[{ADAPTER_GROUP}]\nwarp = broken_adapter_mod:Warp\n", encoding="utf-8")
    (tmp_path / "broken_adapter_mod.py").write_text("import not_a_real_module_xyz\n",
                                                    encoding="utf-8")
    return tmp_path


def test_adapter_that_fails_to_import_is_named(broken_dist: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(broken_dist))
    reg: Registry[type[Adapter]] = Registry(ADAPTER_GROUP, "adapter", check_adapter_class)
    assert "warp" in reg.names()  # listed without importing
    assert "broken_adapter_mod" not in sys.modules
    with pytest.raises(PluginLoadError) as info:
        reg.get("warp")
    message = info.value.message
    assert "adapter 'warp' from package 'broken-adapters'" in message
    assert "warp = broken_adapter_mod:Warp" in message
    assert "ModuleNotFoundError" in message
    assert reg.get("kinematic") is KinematicAdapter  # the others keep working


def test_cli_names_the_broken_adapter(broken_dist: Path) -> None:
    env = {"PYTHONPATH": str(broken_dist), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run([sys.executable, "-m", "missionlang", "run",
                           "missions/preflight.yaml", "--adapter", "warp", "--until", "1 s"],
                          cwd=REPO, capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 1, proc.stderr
    assert "adapter 'warp' from package 'broken-adapters'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_check_adapter_class() -> None:
    assert check_adapter_class(KinematicAdapter) is None
    assert check_adapter_class(dict) is not None

    class Nameless(KinematicAdapter):
        name = ""

    assert "name" in (check_adapter_class(Nameless) or "")


def test_choose_adapter() -> None:
    assert choose_adapter("replay", "kinematic") == ("replay", None)
    assert choose_adapter(None, "replay") == ("replay", None)
    assert choose_adapter(None, None) == (DEFAULT_ADAPTER, None)
    name, note = choose_adapter(None, "sim_that_is_not_installed")
    assert name == DEFAULT_ADAPTER and note and "sim_that_is_not_installed" in note


# ---------------------------------------------------------------------- kinematic
def test_kinematic_publishes_every_standard_signal_with_its_type() -> None:
    a = KinematicAdapter()
    values = a.observe(0.0)
    expected = set(STANDARD_SIGNALS) - INTERPRETER_SIGNALS
    assert set(values) == expected == set(a.signals())
    py = {SignalType.FLOAT: float, SignalType.INT: int, SignalType.BOOL: bool,
          SignalType.RECORDS: tuple}
    for name, value in values.items():
        assert type(value) is py[STANDARD_SIGNALS[name].type], name
    assert values["autopilot.sdk_mode"] is True and values["arm.powered"] is True
    assert values["battery.percent"] == 100.0
    assert values["camera.markers_visible"] >= 1
    assert a.capabilities() == COMMANDS


def test_takeoff_is_bounded_and_does_not_overshoot() -> None:
    a = KinematicAdapter()
    c = a.config
    trace = _fly(a, {"position_setpoint": [0.0, 0.0, 1.5]}, 6.0)
    zs = [o["pose.z"] for o in trace]
    speeds = [o["speed"] for o in trace]
    assert max(speeds) <= c.max_speed_m_s + 1e-9
    vz = [o["velocity.z"] for o in trace]
    accels = [abs(b - a_) / DT for a_, b in zip(vz, vz[1:], strict=False)]
    assert max(accels) <= c.max_accel_m_s2 + 1e-6
    assert max(zs) <= 1.5 + 1e-3  # braking in time: no overshoot
    assert zs[-1] == pytest.approx(1.5, abs=1e-3)
    assert trace[-1]["tracking.error"] == pytest.approx(0.0, abs=1e-3)
    assert trace[0]["autopilot.armed"] is True
    assert trace[10]["pose.pitch"] == pytest.approx(0.0)  # vertical: no tilt


def test_horizontal_move_tilts_and_lands() -> None:
    a = KinematicAdapter()
    _fly(a, {"position_setpoint": [0.0, 0.0, 1.0]}, 4.0)
    trace = _fly(a, {"position_setpoint": [3.0, 0.0, 1.0]}, 5.0, start=4.0)
    assert trace[2]["pose.pitch"] > 0.05  # nose down to accelerate forward (x)
    assert trace[-1]["pose.x"] == pytest.approx(3.0, abs=1e-2)
    landed = _fly(a, {"position_setpoint": [3.0, 0.0, 0.0]}, 5.0, start=9.0)
    assert landed[-1]["pose.z"] == 0.0
    assert landed[-1]["autopilot.armed"] is False


def test_velocity_setpoint_and_ground() -> None:
    a = KinematicAdapter()
    trace = _fly(a, {"velocity_setpoint": [0.0, 5.0, 0.0]}, 3.0)
    assert trace[-1]["velocity.y"] == pytest.approx(a.config.max_speed_m_s)
    down = _fly(a, {"velocity_setpoint": [0.0, 0.0, -1.0]}, 1.0, start=3.0)
    assert all(o["pose.z"] == 0.0 for o in down)  # the ground stops it


def test_yaw_turns_at_a_bounded_rate() -> None:
    a = KinematicAdapter()
    trace = _fly(a, {"yaw_setpoint": math.radians(90)}, 4.0)
    yaws = [o["pose.yaw"] for o in trace]
    rates = [abs(b - a_) / DT for a_, b in zip(yaws, yaws[1:], strict=False)]
    assert max(rates) <= a.config.max_yaw_rate_rad_s + 1e-9
    assert yaws[-1] == pytest.approx(math.radians(90), abs=1e-3)


def test_battery_drains_linearly_and_gripper_follows_command() -> None:
    a = KinematicAdapter()
    drain = a.config.battery_drain_percent_s
    assert a.observe(60.0)["battery.percent"] == pytest.approx(100.0 - 60 * drain)
    assert a.observe(120.0)["battery.percent"] == pytest.approx(100.0 - 120 * drain)
    assert a.observe(1e6)["battery.percent"] == 0.0
    assert a.observe(1e6)["battery.voltage"] == pytest.approx(21.0)
    a.command(1e6, {"gripper": "engage"})
    assert a.observe(1e6 + 0.02)["gripper.engaged"] is True
    a.command(1e6 + 0.02, {"gripper": "release"})
    assert a.observe(1e6 + 0.04)["gripper.engaged"] is False


def test_inject_overrides_from_a_time_and_clears() -> None:
    a = KinematicAdapter()
    a.inject(1.0, "autopilot.sdk_mode", False)
    a.inject(2.0, "autopilot.sdk_mode", None)
    a.inject(0.5, "camera.markers_visible", 0)
    assert a.observe(0.4)["camera.markers_visible"] == 1
    assert a.observe(0.5)["camera.markers_visible"] == 0
    assert a.observe(1.0)["autopilot.sdk_mode"] is False
    assert a.observe(2.0)["autopilot.sdk_mode"] is True
    a.inject(3.0, "pose.z", float("nan"))
    assert math.isnan(a.observe(3.0)["pose.z"])
    with pytest.raises(ValueError, match="did you mean 'battery.percent'"):
        a.inject(0.0, "battery.percnt", 10.0)


def test_observe_is_repeatable_and_forward_only() -> None:
    a = KinematicAdapter()
    a.command(0.0, {"position_setpoint": [1.0, 0.0, 1.0]})
    first = a.observe(0.5)
    assert a.observe(0.5) == first
    with pytest.raises(AdapterError, match="earlier"):
        a.observe(0.4)


def test_malformed_commands_are_rejected_and_the_rest_applied() -> None:
    a = KinematicAdapter()
    with pytest.raises(CommandRejected) as info:
        a.command(0.0, {"position_setpoint": "up", "gripper": "engage", "warp": 9})
    assert len(info.value.problems) == 2
    assert "position_setpoint must be [x, y, z]" in info.value.problems[0]
    assert "no command 'warp'" in info.value.problems[1]
    assert a.observe(0.02)["gripper.engaged"] is True
    assert a.observe(0.02)["pose.z"] == 0.0


def _noisy_world(tmp_path: Path) -> Path:
    world = tmp_path / "noisy.yaml"
    world.write_text("start: {x: 1 m, z: 0 m, yaw: 90 deg}\n"
                     "noise: {position: 1 cm, velocity: 2 cm/s}\n"
                     "battery: {start: 80 %, drain: 0.5 %/s}\n", encoding="utf-8")
    return world


def test_world_file_and_seeded_noise(tmp_path: Path) -> None:
    world = _noisy_world(tmp_path)
    a = KinematicAdapter(seed=3, world=world)
    assert a.config.start_x_m == 1.0 and a.config.noise_position_m == pytest.approx(0.01)
    assert a.config.start_yaw_rad == pytest.approx(math.pi / 2)
    assert a.observe(2.0)["battery.percent"] == pytest.approx(79.0)
    ts = [k * DT for k in range(50)]
    first = KinematicAdapter(seed=3, world=world)
    xs = [first.observe(t)["pose.x"] for t in ts]
    same = KinematicAdapter(seed=3, world=world)
    other = KinematicAdapter(seed=4, world=world)
    assert xs == [same.observe(t)["pose.x"] for t in ts]
    assert xs != [other.observe(t)["pose.x"] for t in ts]
    assert len(set(xs)) > 1  # noise is on
    quiet = KinematicAdapter(seed=3)
    assert len({quiet.observe(t)["pose.x"] for t in ts}) == 1  # and off by default


@pytest.mark.parametrize("text, message", [
    ("start: {x: 1 s}\n", "w.yaml:1:12: start.x: expected a length (m), got a duration"),
    ("limits: {max_sped: 2 m/s}\n", "w.yaml:1:10: unknown key 'limits.max_sped'"),
    ("wind: {speed: 3 m/s}\n", "w.yaml:1:1: unknown section 'wind'"),
    ("limits: {max_speed: 0 m/s}\n", "max_speed_m_s must be positive"),
])
def test_world_file_problems_are_located(tmp_path: Path, text: str, message: str) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(text, encoding="utf-8")
    with pytest.raises(AdapterError) as info:
        KinematicAdapter(world=world)
    assert message in info.value.message


def test_default_config_is_plausible() -> None:
    c = KinematicConfig()
    assert 0 < c.max_speed_m_s <= 5 and 0 < c.max_accel_m_s2 <= 5
    assert c.noise_position_m == c.noise_velocity_m_s == c.noise_yaw_rad == 0.0


# ---------------------------------------------------------------------- replay
def _recorded(tmp_path: Path) -> Path:
    mission = compile_file(REPO / "missions" / "preflight.yaml").mission
    assert mission is not None
    log = tmp_path / "run.jsonl"
    run_mission(mission, KinematicAdapter(rate_hz=mission.rate_hz),
                events_script=[ScheduledEvent(2.5, "go")], log_path=log)
    return log


def test_replay_returns_recorded_tables_and_events(tmp_path: Path) -> None:
    log = _recorded(tmp_path)
    data = read_log(log)
    tables = dict(data.observations())
    r = ReplayAdapter(world=log, rate_hz=50.0)
    assert set(r.signals()) == set(KinematicAdapter().signals())
    assert r.capabilities() == COMMANDS
    assert r.observe(1.0) == tables[1.0]
    assert len(r.observe(1.0)) == len(r.signals())  # the full table, not the changes
    assert r.poll_events(2.5) == ("go",)
    assert r.poll_events(2.48) == ()
    r.command(1.0, {"position_setpoint": [0, 0, 1]})  # records nothing, raises nothing
    with pytest.raises(AdapterError, match="no observation at t=99"):
        r.observe(99.0)


def test_replay_needs_a_matching_log(tmp_path: Path) -> None:
    with pytest.raises(AdapterError) as info:
        ReplayAdapter()
    assert info.value.hint and "--world" in info.value.hint
    log = _recorded(tmp_path)
    with pytest.raises(AdapterError, match="recorded at 50 Hz"):
        ReplayAdapter(world=log, rate_hz=20.0)
    junk = tmp_path / "junk.jsonl"
    junk.write_text('{"type": "obs", "t": 0}\n', encoding="utf-8")
    with pytest.raises(AdapterError, match="no header"):
        ReplayAdapter(world=junk)


def test_replay_drops_signals_the_adapter_stopped_publishing(tmp_path: Path) -> None:
    log = tmp_path / "hand.jsonl"
    with RunLogWriter(log) as w:
        w.write({"type": "header", "log_format": 1, "rate_hz": 50.0})
        w.write({"type": "obs", "t": 0.0, "signals": {"pose.z": 0.0, "battery.percent": 90.0}})
        w.write({"type": "obs", "t": 0.02, "signals": {}, "removed": ["pose.z"]})
    r = ReplayAdapter(world=log)
    assert r.observe(0.0) == {"pose.z": 0.0, "battery.percent": 90.0}
    assert r.observe(0.02) == {"battery.percent": 90.0}
