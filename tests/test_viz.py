"""Seeing a run: the scene captured from the sim adapter, its rendering (pixels where the
bodies are, z up, deterministic), the video written and read back, the plot's panels, and
``missionlang run --video / --plot`` with its error paths."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pymunk
import pytest
from typer.testing import CliRunner

from missionlang.adapters.kinematic import KinematicAdapter
from missionlang.adapters.sim import SimAdapter
from missionlang.cli.app import app
from missionlang.viz.plot import PLOTTED_SIGNALS, PlotRecorder
from missionlang.viz.scene import Box, capturable, capture
from missionlang.viz.video import DEFAULT_SIZE_PX, VideoRecorder, View, render, video_codec

PREFLIGHT = "missions/preflight.yaml"
RATE_HZ = 50.0
SKY = (250, 244, 236)
VEHICLE = (55, 55, 55)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _pixel(image: np.ndarray, view: View, point_m: tuple[float, float]) -> tuple[int, ...]:
    u, v = view.px(point_m)
    return tuple(int(c) for c in image[round(v), round(u)])


def _close(a: tuple[int, ...], b: tuple[int, ...], tol: int = 12) -> bool:
    return all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


@pytest.fixture(scope="module")
def sim() -> SimAdapter:
    adapter = SimAdapter(seed=0)
    for k in range(11):  # 0.2 s of hover: the bodies have moved off their exact start
        adapter.observe(k / RATE_HZ)
        adapter.command(k / RATE_HZ, {})
    return adapter


# ---------------------------------------------------------------------- scene
def test_capture_reads_the_bodies_and_the_world(sim: SimAdapter) -> None:
    scene = capture(sim)
    body = sim.vehicle.body
    assert scene.vehicle.center_m == (body.position.x, body.position.y)
    assert scene.vehicle.angle_rad == body.angle
    assert scene.vehicle.size_m == sim.vehicle.config.size_m
    assert scene.arm[2] == sim.gripper.tip_world_m()
    assert scene.arm[0] == pytest.approx(tuple(body.local_to_world(sim.arm.config.mount_local_m)),
                                         abs=1e-3)  # the shoulder sits on its pivot
    w = sim.world_model
    assert [p.marker_id for p in scene.packages] == [p.marker_id for p in w.packages]
    assert not any(p.attached for p in scene.packages)
    assert {s.marker_id for s in scene.slots} == {s.marker_id for s in w.shelf.slots}
    assert len(scene.shelf_boards) == len({s.z_m for s in w.shelf.slots})
    assert scene.wall is None and scene.payload is None  # table_shelf has no wall
    x_min, x_max, z_min, z_max = scene.bounds_m
    assert x_min < w.start.x_m < x_max and x_min < w.table.left_m
    assert max(s.x_m for s in w.shelf.slots) < x_max and z_min < 0.0 <= w.start.z_m < z_max
    assert capture(sim).bounds_m == scene.bounds_m  # fixed for the adapter: no camera jumps


def test_bounds_do_not_follow_a_moving_package() -> None:
    adapter = SimAdapter(seed=0)
    before = capture(adapter).bounds_m
    adapter.package_bodies[0].position = (10.0, 5.0)  # carried far away
    scene = capture(adapter)
    assert scene.packages[0].box.center_m == (10.0, 5.0)
    assert scene.bounds_m == before


def test_capturable_is_the_sim_adapter_only() -> None:
    assert capturable(SimAdapter) and not capturable(KinematicAdapter)


def test_payload_outline_from_the_payload_body(repo: Path) -> None:
    adapter = SimAdapter(seed=1, world=repo / "tests/worlds/wall_airborne.yaml")
    scene = capture(adapter)
    assert scene.wall is not None and scene.wall.roi_m == (1.3, 1.7)
    assert scene.table is None and scene.packages == ()
    body = pymunk.Body(0.09, 1e-4)
    body.position = (1.0, 1.2)
    adapter.space.add(body, pymunk.Poly.create_box(body, (0.06, 0.04)))
    adapter.payload_body = body  # type: ignore[attr-defined]  # the attribute to come
    outline = capture(adapter).payload
    assert outline is not None and len(outline) == 4
    assert [c for p in sorted(outline) for c in p] == pytest.approx(
        [0.97, 1.18, 0.97, 1.22, 1.03, 1.18, 1.03, 1.22])
    round_body = pymunk.Body(0.09, 1e-4)
    round_body.position = (0.5, 1.0)
    adapter.space.add(round_body, pymunk.Circle(round_body, 0.02))
    adapter.payload_body = round_body  # type: ignore[attr-defined]
    outline = capture(adapter).payload
    assert outline is not None  # its bounding box
    assert [c for p in outline for c in p] == pytest.approx(
        [0.48, 0.98, 0.52, 0.98, 0.52, 1.02, 0.48, 1.02])


def test_box_corners_turn_counterclockwise() -> None:
    box = Box((1.0, 2.0), (2.0, 1.0), np.pi / 2)
    assert box.corners_m()[0] == pytest.approx((1.5, 1.0))  # bottom-left, turned a quarter
    assert box.at(1.0, 0.0) == pytest.approx((1.0, 3.0))


# ---------------------------------------------------------------------- render
def test_view_fits_the_bounds_with_z_up() -> None:
    view = View.fit((-1.0, 3.0, 0.0, 2.0), (960, 540))
    for corner in ((-1.0, 0.0), (3.0, 0.0), (-1.0, 2.0), (3.0, 2.0)):
        u, v = view.px(corner)
        assert 0 <= u <= 960 and 40 <= v <= 540
    assert view.px((0.0, 1.0))[1] < view.px((0.0, 0.0))[1]  # higher is further up
    assert view.px((1.0, 0.0))[0] - view.px((0.0, 0.0))[0] == pytest.approx(view.metres(1.0))
    with pytest.raises(ValueError, match="bounds_m"):
        View.fit((1.0, 1.0, 0.0, 2.0))


def test_render_draws_the_vehicle_where_it_is(sim: SimAdapter) -> None:
    scene = capture(sim)
    view = View.fit(scene.bounds_m)
    image = render(scene, "hover", 0.2, view)
    assert image.shape == (DEFAULT_SIZE_PX[1], DEFAULT_SIZE_PX[0], 3)
    assert image.dtype == np.uint8
    centre = scene.vehicle.center_m
    assert _close(_pixel(image, view, centre), VEHICLE, 2)
    assert _pixel(image, view, (centre[0], centre[1] + 0.4)) == SKY  # z is up: sky above
    # Moved by hand (render is a pure function of the scene): the body follows, sky behind.
    moved = dataclasses.replace(scene, vehicle=Box((centre[0] + 1.0, centre[1] + 0.3),
                                                   scene.vehicle.size_m, 0.3))
    image2 = render(moved, "hover", 0.2, view)
    assert _close(_pixel(image2, view, moved.vehicle.center_m), VEHICLE, 2)
    assert _pixel(image2, view, centre) == SKY
    # Packages in the colour they are named after, the table under them.
    green = next(p for p in scene.packages if p.name == "green")
    inside = green.box.at(-0.35 * green.box.size_m[0], -0.3 * green.box.size_m[1])
    assert _close(_pixel(image, view, inside), (70, 165, 60))
    assert render(scene, "hover", 0.2, view).tobytes() == image.tobytes()  # deterministic


def test_an_attached_package_is_outlined() -> None:
    adapter = SimAdapter(seed=0)
    scene = capture(adapter)
    view = View.fit(scene.bounds_m)
    package = scene.packages[0]
    held = dataclasses.replace(scene, packages=(dataclasses.replace(package, attached=True),
                                                *scene.packages[1:]))
    edge = package.box.at(-package.box.size_m[0] / 2, 0.0)
    assert not _close(_pixel(render(scene, "", 0.0, view), view, edge), (0, 215, 255), 40)
    assert _close(_pixel(render(held, "", 0.0, view), view, edge), (0, 215, 255), 40)


@pytest.mark.parametrize("suffix,codec", [(".mp4", "mp4v"), (".avi", "MJPG"), (".MP4", "mp4v")])
def test_video_codec_by_suffix(suffix: str, codec: str) -> None:
    assert video_codec(Path(f"out{suffix}")) == codec


def test_video_codec_rejects_other_suffixes() -> None:
    with pytest.raises(ValueError, match=r"'\.mkv'.*\.mp4.*\.avi"):
        video_codec(Path("out.mkv"))


@pytest.mark.parametrize("suffix", [".mp4", ".avi"])
def test_video_frames_at_mission_time_read_back(tmp_path: Path, suffix: str) -> None:
    adapter = SimAdapter(seed=0)
    path = tmp_path / f"run{suffix}"
    recorder = VideoRecorder(path, adapter)
    for k in range(round(1.0 * RATE_HZ) + 1):  # 1 s at 50 Hz: frames at 0, 1/30, ..., 1 s
        t = k / RATE_HZ
        recorder(t, "hover", adapter.observe(t))
        adapter.command(t, {})
    recorder.close()
    assert recorder.frames == 31 and recorder.duration_s == pytest.approx(31 / 30)
    capture_ = cv2.VideoCapture(str(path))
    assert capture_.get(cv2.CAP_PROP_FPS) == 30.0
    frames = []
    while True:
        ok, frame = capture_.read()
        if not ok:
            break
        frames.append(frame)
    capture_.release()
    assert len(frames) == 31
    assert frames[0].shape == (540, 960, 3)
    scene = capture(adapter)
    u, v = recorder.view.px(scene.vehicle.center_m)
    assert int(frames[-1][round(v), round(u)].mean()) < 100  # the dark body, through the codec


def test_video_recorder_refuses_other_adapters(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="sim adapter"):
        VideoRecorder(tmp_path / "v.mp4", KinematicAdapter())


def test_a_slow_mission_rate_repeats_frames(tmp_path: Path) -> None:
    adapter = SimAdapter(seed=0)
    recorder = VideoRecorder(tmp_path / "v.avi", adapter, fps=30.0)
    for k in range(3):  # ticks at 0, 0.1, 0.2 s
        recorder(k / 10, "hover", adapter.observe(k / 10))
    recorder.close()
    assert recorder.frames == 7  # frames 0..6 (0.2 s * 30 + 1)


# ---------------------------------------------------------------------- plot
def _hover_record(signals: dict[str, Any] | None = None) -> PlotRecorder:
    record = PlotRecorder()
    for k in range(100):
        t = k / RATE_HZ
        values = {"pose.x": 0.01 * k, "pose.z": 1.0, "estimator.thrust_gain": 0.17,
                  "estimator.contact_force.x": 0.0, "estimator.contact_force.z": -1.0,
                  "estimator.contact_force": 1.0} if signals is None else signals
        record(t, "a" if t < 1.0 else "b.c", values)
    return record


def _texts(record: PlotRecorder) -> list[str]:
    return [t.get_text() for ax in record.figure().axes for t in ax.texts]


def test_plot_recorder_keeps_the_plotted_signals_and_the_state_runs() -> None:
    record = _hover_record()
    assert record.published == set(PLOTTED_SIGNALS)
    assert record.runs() == [("a", 0, 50), ("b.c", 50, 100)]
    assert _texts(record) == []  # every panel has its data
    axes = record.figure(title="t").axes
    assert [label.get_text() for label in axes[1].get_yticklabels()] == ["a", "b.c"]
    assert {line.get_label() for line in axes[0].get_lines()} >= {"a", "b.c", "start", "end"}


def test_plot_panels_without_their_signals_say_not_published(tmp_path: Path) -> None:
    record = _hover_record({"pose.x": 0.0, "pose.z": 1.0, "battery.percent": 90.0})
    assert record.published == {"pose.x", "pose.z"}
    texts = _texts(record)
    assert len(texts) == 2 and all(t.startswith("not published") for t in texts)
    record.write(tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes().startswith(PNG_MAGIC)


def test_plot_of_no_ticks_says_so(tmp_path: Path) -> None:
    texts = _texts(PlotRecorder())
    assert texts and all(t.startswith("no ticks recorded") for t in texts)
    PlotRecorder().write(tmp_path / "empty.png")
    assert (tmp_path / "empty.png").read_bytes().startswith(PNG_MAGIC)


# ---------------------------------------------------------------------- CLI
def _events(tmp_path: Path) -> Path:
    path = tmp_path / "events.yaml"
    path.write_text("- {at: 2 s, event: go}\n", encoding="utf-8")
    return path


def test_cli_writes_video_and_plot_on_sim(runner: CliRunner, in_repo: Path,
                                          tmp_path: Path) -> None:
    args = ["run", PREFLIGHT, "--adapter", "sim", "--events", str(_events(tmp_path)),
            "--until", "3 s"]
    plain = runner.invoke(app, args)
    video, plot = tmp_path / "out.mp4", tmp_path / "out.png"
    result = runner.invoke(app, [*args, "--video", str(video), "--plot", str(plot)])
    assert "Traceback" not in result.output
    assert result.exit_code == plain.exit_code  # recording changes nothing of the run
    assert result.stdout.splitlines()[0] == plain.stdout.splitlines()[0]
    ticks = next(line for line in plain.stdout.splitlines() if "sim time" in line)
    sim_time = float(ticks.split()[2])
    frames = int(sim_time * 30 + 1e-9) + 1
    assert f"video: {video} ({frames} frames, {frames / 30:.1f} s)" in result.stdout
    assert f"plot: {plot}" in result.stdout
    capture_ = cv2.VideoCapture(str(video))
    assert capture_.get(cv2.CAP_PROP_FRAME_COUNT) == frames
    assert plot.read_bytes().startswith(PNG_MAGIC)


def test_cli_plot_on_kinematic(runner: CliRunner, in_repo: Path, tmp_path: Path) -> None:
    plot = tmp_path / "k.png"
    result = runner.invoke(app, ["run", PREFLIGHT, "--adapter", "kinematic", "--events",
                                 str(_events(tmp_path)), "--plot", str(plot)])
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[-1] == f"plot: {plot}"
    assert plot.read_bytes().startswith(PNG_MAGIC)


def test_cli_quiet_prints_no_file_lines(runner: CliRunner, in_repo: Path,
                                        tmp_path: Path) -> None:
    plot = tmp_path / "q.png"
    result = runner.invoke(app, ["run", PREFLIGHT, "--until", "1 s", "-q", "--plot", str(plot)])
    assert result.exit_code == 1 and result.stdout == ""  # a timeout, as without --plot
    assert plot.is_file()


@pytest.mark.parametrize("option,name,extra,message", [
    ("--video", "out.mkv", [], "--video: cannot write a file with '.mkv'; name it .mp4 or .avi"),
    ("--video", "out", [], "--video: cannot write a file with no suffix"),
    ("--plot", "out.jpg", [], "--plot: cannot write a file with '.jpg'; name it .png"),
    ("--plot", "missing/out.png", [], "--plot: no such folder: "),
    ("--video", "file.txt/out.mp4", [], "--video: no such folder: "),
    ("--plot", "folder.png", [], " is a folder; give a file name"),
    ("--video", "out.mp4", ["--adapter", "kinematic"],
     "--video draws the sim adapter's scene, and adapter 'kinematic' has none; run with "
     "--adapter sim (--plot works on any adapter)"),
], ids=["mkv", "no-suffix", "jpg", "missing-folder", "parent-is-a-file", "is-a-folder",
        "kinematic"])
def test_cli_recording_errors_exit_1_before_the_run(
        runner: CliRunner, in_repo: Path, tmp_path: Path, option: str, name: str,
        extra: list[str], message: str) -> None:
    (tmp_path / "file.txt").write_text("x", encoding="utf-8")
    (tmp_path / "folder.png").mkdir()
    out = tmp_path / name
    result = runner.invoke(app, ["run", PREFLIGHT, option, str(out), *extra])
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("missionlang run: ")
    assert message in lines[0]
    assert result.stdout == ""  # nothing ran
    assert not out.is_file()


def test_cli_unwritable_folder_exits_1(runner: CliRunner, in_repo: Path) -> None:
    # /proc takes no new files, not even from root (a chmod-ed folder would not stop root).
    result = runner.invoke(app, ["run", PREFLIGHT, "--plot", "/proc/missionlang-test.png"])
    assert result.exit_code == 1
    assert result.stderr.startswith("missionlang run: --plot: cannot write ")
    assert "Traceback" not in result.output
