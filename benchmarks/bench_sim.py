"""Simulation speed: the real-time factor of the ``sim`` adapter flying a hover-and-waypoint
flight, with the analytic and with the rendered camera, against the bare pymunk step of the
same world, in one process on one core.

    python benchmarks/bench_sim.py [--reps 7] [--json FILE] [--no-pin]

Keys written with --json (every figure is measured in this run):

* ``rtf_analytic``: simulated seconds per wall second of the whole adapter (1 kHz physics with
  the autopilot, wind, the IMU, the gripper check, both estimators, the acceleration
  controller at 50 Hz on position setpoints and the analytic camera at its 10 Hz frame rate);
  target >= 100 (``rtf_target``).
* ``rtf_rendered``: the same flight with ``SimAdapter(camera_mode="rendered")`` (each camera
  frame drawn and decoded with cv2.aruco); target >= 20 (``rtf_rendered_target``).
  ``rendered_source`` says how it was measured: ``"adapter"``, or, with an adapter that has no
  ``camera_mode`` yet, ``"detect_on_analytic_frames"``: the analytic flight's wall time plus
  :meth:`RenderedCamera.detect` timed on the very frames (time, markers, camera pose) the
  analytic camera saw in it.
* ``rtf_pymunk_floor``: only ``space.step`` of the same world, built the same way, for the same
  simulated time with nothing flying it (the vehicle falls and lands, everything falls
  asleep): what pymunk alone costs at rest.
* ``rtf_pymunk_in_flight``: the wall time of the space's physics steps inside one analytic
  flight (the adapter's ``_space_step`` calls, timed one by one, in a separate flight):
  pymunk's share of the flown world, with the arm's constraints and the vehicle awake. The
  adapter calls Chipmunk's step directly when pymunk's Python bookkeeping around it has
  nothing to do (missionlang.sim._body_access.space_stepper), so this is cheaper than
  ``space.step``, which the floor below times.

Each ``rtf_*`` is the median over the reps, with ``*_p90`` (the p90 of the wall time, i.e.
the slow end) and ``*_spread`` ([slowest, fastest] rep); ``rtf_analytic_cpu`` and
``rtf_rendered_cpu`` are the same flights per second of this process's CPU time (less
disturbed by other jobs on a shared machine than the wall time, which is the real-time factor
proper); then the flight's final tracking error and the conditions.

The flight: 20 s at 50 Hz starting in the air at the table_shelf world's (0, 1.5 m) with its
vehicle's mass and inertia (the world file's own start is now landed, motors off): hover for
2 s, then position setpoints (1.0, 0, 2.0) m, (0.0, 0, 1.5) m and (0.5, 0, 1.8) m at 2, 8 and
14 s. The adapter is built before the clock starts; the loop is the runner's (observe, then
command). The garbage collector is off while a flight is timed. Timings on a shared machine
are noisy: read the spread, and compare medians of runs made one after the other.
"""

from __future__ import annotations

import argparse
import gc
import inspect
import json
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from missionlang.adapters.sim import SimAdapter
from missionlang.sim.camera import RenderedCamera
from missionlang.sim.vehicle import VehicleConfig

RATE_HZ = 50.0
FLIGHT_S = 20.0
START_M = (0.0, 1.5)  # (x, z): table_shelf's start before it became a landed one
WAYPOINTS: dict[int, dict[str, Any]] = {
    round(2.0 * RATE_HZ): {"position_setpoint": [1.0, 0.0, 2.0]},
    round(8.0 * RATE_HZ): {"position_setpoint": [0.0, 0.0, 1.5]},
    round(14.0 * RATE_HZ): {"position_setpoint": [0.5, 0.0, 1.8]},
}
TARGET_RTF = 100.0
TARGET_RENDERED_RTF = 20.0
HAS_CAMERA_MODE = "camera_mode" in inspect.signature(SimAdapter.__init__).parameters


def _pin_to_one_core() -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return f"pinned to CPU {cpu}"


def make_adapter(seed: int, camera_mode: str = "analytic") -> SimAdapter:
    """The benchmark's adapter: the default world, the vehicle in the air at START_M."""
    world = SimAdapter(seed=seed).world_model
    config = VehicleConfig(mass_kg=world.vehicle.mass_kg,
                           moment_kg_m2=world.vehicle.inertia_kg_m2, start_position_m=START_M)
    kwargs: dict[str, Any] = {"camera_mode": camera_mode} if HAS_CAMERA_MODE else {}
    return SimAdapter(seed=seed, rate_hz=RATE_HZ, vehicle_config=config, **kwargs)


def fly(seed: int = 0, camera_mode: str = "analytic", record_frames: bool = False
        ) -> tuple[float, float, list[tuple[float, list[Any], Any]], float]:
    """Wall seconds of one flight, its final tracking error (m), with ``record_frames`` the
    (time, markers, camera pose) of each camera call (recording adds to the time), and the
    flight's CPU seconds (this process's: not counting the time other jobs held the core)."""
    adapter = make_adapter(seed, camera_mode)
    frames: list[tuple[float, list[Any], Any]] = []
    if record_frames:
        detect = adapter.camera.detect

        def recording_detect(t_s: float, markers: Any, camera_pose: Any) -> Any:
            frames.append((t_s, list(markers), camera_pose.copy()))
            return detect(t_s, markers, camera_pose)

        adapter.camera.detect = recording_detect  # type: ignore[method-assign]
    ticks = round(FLIGHT_S * RATE_HZ)
    empty: dict[str, Any] = {}
    obs: Any = None
    gc.disable()
    try:
        cpu_start = time.process_time()
        start = time.perf_counter()
        for k in range(ticks + 1):
            t = k / RATE_HZ
            obs = adapter.observe(t)
            adapter.command(t, WAYPOINTS.get(k, empty))
        wall = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
    finally:
        gc.enable()
    adapter.close()
    return wall, float(obs["tracking.error"]), frames, cpu


def pymunk_floor(seed: int = 0) -> float:
    """Wall seconds of ``space.step`` alone on the same world for the flight's simulated time
    (no autopilot: the vehicle body falls and lands; the packages rest, then sleep)."""
    adapter = make_adapter(seed)
    space, dt = adapter.space, adapter.vehicle.dt_s
    steps = round(FLIGHT_S / dt)
    gc.disable()
    try:
        start = time.perf_counter()
        for _ in range(steps):
            space.step(dt)
        wall = time.perf_counter() - start
    finally:
        gc.enable()
    return wall


def pymunk_in_flight(seed: int = 0) -> float:
    """Wall seconds spent inside ``space.step`` during one analytic flight."""
    adapter = make_adapter(seed)
    # The adapter steps its space through _space_step (space.step, or the same C step without
    # pymunk's Python bookkeeping when there is none to do); time that.
    step = adapter._space_step
    spent = [0.0]
    clock = time.perf_counter

    def timed_step(dt: float) -> None:
        start = clock()
        step(dt)
        spent[0] += clock() - start

    adapter._space_step = timed_step
    empty: dict[str, Any] = {}
    gc.disable()
    try:
        for k in range(round(FLIGHT_S * RATE_HZ) + 1):
            t = k / RATE_HZ
            adapter.observe(t)
            adapter.command(t, WAYPOINTS.get(k, empty))
    finally:
        gc.enable()
    return spent[0]


def rendered_detect_wall(frames: list[tuple[float, list[Any], Any]]) -> tuple[float, float]:
    """Wall and CPU seconds of :meth:`RenderedCamera.detect` on ``frames`` (the analytic
    flight's)."""
    camera = make_adapter(0).camera
    rendered = RenderedCamera(camera.intrinsics, seed=0, occluders=camera.occluders)
    gc.disable()
    try:
        cpu_start = time.process_time()
        start = time.perf_counter()
        for t_s, markers, pose in frames:
            rendered.detect(t_s, markers, pose)
        wall = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
    finally:
        gc.enable()
    return wall, cpu


def _p90(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))]


def _rtf(walls: list[float], prefix: str, figures: dict[str, Any]) -> None:
    figures[prefix] = FLIGHT_S / statistics.median(walls)
    figures[f"{prefix}_p90"] = FLIGHT_S / _p90(walls)
    figures[f"{prefix}_spread"] = [FLIGHT_S / max(walls), FLIGHT_S / min(walls)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=7, help="flights per measure (default 7)")
    parser.add_argument("--json", dest="json_file")
    parser.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    args = parser.parse_args()
    reps = max(3, args.reps)
    pinning = "not pinned (--no-pin)" if args.no_pin else _pin_to_one_core()

    flights, floors, in_flight, rendered, errors = [], [], [], [], []
    flights_cpu, rendered_cpu = [], []
    fly(0)  # warm-up: imports, caches
    if HAS_CAMERA_MODE:
        fly(0, "rendered")  # warm-up: cv2, textures
    source = "adapter" if HAS_CAMERA_MODE else "detect_on_analytic_frames"
    for rep in range(reps):  # the measures take turns, so drifts in machine load hit all
        wall, error, _, cpu = fly(rep)
        flights.append(wall)
        flights_cpu.append(cpu)
        errors.append(error)
        floors.append(pymunk_floor(rep))
        in_flight.append(pymunk_in_flight(rep))
        if HAS_CAMERA_MODE:
            wall, _, _, cpu = fly(rep, "rendered")
            rendered.append(wall)
            rendered_cpu.append(cpu)
        else:
            frames = fly(rep, record_frames=True)[2]
            detect_wall, detect_cpu = rendered_detect_wall(frames)
            rendered.append(flights[-1] + detect_wall)
            rendered_cpu.append(flights_cpu[-1] + detect_cpu)
    figures: dict[str, Any] = {}
    _rtf(flights, "rtf_analytic", figures)
    _rtf(rendered, "rtf_rendered", figures)
    _rtf(floors, "rtf_pymunk_floor", figures)
    _rtf(in_flight, "rtf_pymunk_in_flight", figures)
    figures["rtf_analytic_cpu"] = FLIGHT_S / statistics.median(flights_cpu)
    figures["rtf_rendered_cpu"] = FLIGHT_S / statistics.median(rendered_cpu)
    figures.update({
        "rendered_source": source,
        "rtf_target": TARGET_RTF,
        "rtf_rendered_target": TARGET_RENDERED_RTF,
        "final_tracking_error_m": max(errors),
        "flight_s": FLIGHT_S,
        "reps": reps,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "pinning": pinning,
    })
    print(f"bench_sim: {reps} flights of {FLIGHT_S:g} s simulated per measure, real-time "
          f"factor (simulated s per wall s): median, p90 and [slowest, fastest]; {pinning}")
    print(f"{'measure':<44} {'median':>8} {'p90':>8} {'spread':>17}  note")
    rows = [
        ("rtf_analytic (sim adapter, analytic cam)", "rtf_analytic",
         f"target >= {TARGET_RTF:g}"),
        ("rtf_rendered (sim adapter, rendered cam)", "rtf_rendered",
         f"target >= {TARGET_RENDERED_RTF:g}; {source}"),
        ("rtf_pymunk_in_flight (its physics steps)", "rtf_pymunk_in_flight",
         "pymunk's share of the flight"),
        ("rtf_pymunk_floor (space.step only, at rest)", "rtf_pymunk_floor",
         "same world, same time"),
    ]
    for label, key, note in rows:
        low, high = figures[f"{key}_spread"]
        print(f"{label:<44} {figures[key]:>8.1f} {figures[f'{key}_p90']:>8.1f} "
              f"{f'[{low:.1f}, {high:.1f}]':>17}  {note}")
    print(f"per CPU second (this process's CPU time, not counting other jobs on the core): "
          f"analytic {figures['rtf_analytic_cpu']:.1f}, rendered "
          f"{figures['rtf_rendered_cpu']:.1f}")
    print(f"final tracking error {max(errors) * 100:.1f} cm")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
