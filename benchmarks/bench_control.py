"""Control-layer speed: the closed-form degree-9 reference against the numpy 10×10 boundary-value
solve (the anchor's method, the original's), and the acceleration controller in pure Python
against the same arithmetic in numpy, side by side in one process on one core.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_control.py [--reps 300] [--batch 200]
                                                              [--json FILE] [--no-pin]

Keys written with --json: poly9_build_us, poly9_sample_us (closed form, 3 axes),
poly9_solve_build_us, poly9_solve_sample_us (numpy 10×10 solve, 3 axes), accel_controller_us
(AccelerationController.update), accel_controller_numpy_us, rpyt_from_acceleration_us and
poke_sample_us, each the median per call in µs with a matching ``*_p90_us``; the closed form /
solve ratios, the targets (build <= 30 µs, sample <= 5 µs) and the conditions.

Every figure is the median (p90) over ``--reps`` repetitions of the time of ``--batch``
back-to-back calls divided by the batch (the Python call and loop included). The measures take
turns within each repetition, the garbage collector is off during a batch (as timeit does) and
the process is pinned to one CPU. The two methods of each pair are checked to agree before they
are timed.
"""

# ruff: noqa: E402
# (module-level imports follow a statement: numpy must load after OPENBLAS_NUM_THREADS is set)
from __future__ import annotations

import os

# Before numpy loads: BLAS threads would make the 10×10 solve a multi-core figure.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import gc
import json
import math
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from missionlang.control.acceleration import (
    AccelerationController,
    RPYTCommand,
    TrackingReference,
    VehicleState,
    rpyt_from_acceleration,
)
from missionlang.control.config import (
    GRAVITY_M_S2,
    AccelerationControllerConfig,
)
from missionlang.control.poke import poke
from missionlang.control.trajectory import rest_to_rest

BUILD_TARGET_US = 30.0
SAMPLE_TARGET_US = 5.0
N_INPUTS = 64


# ---- the numpy 10×10 solve baseline (what the anchor measured) -----------------------------------

_K = np.arange(10)
# _FALLING[o, k] = k! / (k − o)! for k ≥ o, else 0: the derivative-o row factor of t^k.
_FALLING = np.array([[math.perm(k, o) for k in range(10)] for o in range(5)], dtype=float)
_POWERS = np.array([[max(k - o, 0) for k in range(10)] for o in range(5)], dtype=float)


class SolvedPoly9:
    """Degree-9 rest-to-rest reference by solving the 10 boundary conditions for the
    coefficients of all axes at once (one 10×10 solve, 3 right-hand sides)."""

    __slots__ = ("start", "coeffs", "duration_s")

    def __init__(self, start: np.ndarray, goal: np.ndarray, duration_s: float) -> None:
        a = np.empty((10, 10))
        a[:5] = _FALLING * (_POWERS == 0)               # t = 0: only t^o survives in row o
        a[5:] = _FALLING * duration_s ** _POWERS         # t = T
        b = np.zeros((10, start.size))
        b[5] = goal - start
        self.start = start
        self.coeffs = np.linalg.solve(a, b)
        self.duration_s = duration_s

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = min(max(t, 0.0), self.duration_s)
        rows = _FALLING[:3] * t ** _POWERS[:3]
        out = rows @ self.coeffs
        return out[0] + self.start, out[1], out[2]


# ---- the controller's arithmetic in numpy ------------------------------------------------------

class NumpyAccelerationController:
    """The same eq. 1-6 and 10 with numpy 3-vectors (scalars through ``math``, since numpy's
    scalar functions would only add overhead): the side-by-side figure for the choice of pure
    Python in AccelerationController."""

    def __init__(self, c: AccelerationControllerConfig) -> None:
        self.kp = np.array([c.position_gain_xy_per_s2] * 2 + [c.position_gain_z_per_s2])
        self.kd = np.array([c.velocity_gain_xy_per_s] * 2 + [c.velocity_gain_z_per_s])
        self.minus_g = np.array([0.0, 0.0, GRAVITY_M_S2])
        self.c = c
        self.tan_tilt = math.tan(c.max_tilt_rad)

    def update(self, t: float, p: np.ndarray, v: np.ndarray, yaw: float, rp: np.ndarray,
               rv: np.ndarray, ra: np.ndarray, ryaw: float, ryaw_rate: float,
               kt: float) -> RPYTCommand:
        c = self.c
        a_fb = self.kp * (rp - p) + self.kd * (rv - v)
        norm = math.sqrt(a_fb @ a_fb)
        if norm > c.max_feedback_acc_m_s2:
            a_fb *= c.max_feedback_acc_m_s2 / norm
        f = a_fb + ra + self.minus_g
        fx, fy, fz = f.tolist()
        fz = max(fz, 1e-6)
        h = math.hypot(fx, fy)
        h_max = fz * self.tan_tilt
        if h > h_max:
            fx, fy = fx * h_max / h, fy * h_max / h
        thrust = math.sqrt(fx * fx + fy * fy + fz * fz)
        sy, cy = math.sin(yaw), math.cos(yaw)
        roll = math.asin((fx * sy - fy * cy) / thrust)
        pitch = math.atan2(fx * cy + fy * sy, fz)
        u = min(max(thrust / kt, c.min_thrust_normalised), c.max_thrust_normalised)
        err = (ryaw - yaw + math.pi) % (2 * math.pi) - math.pi
        rate = min(max(c.yaw_gain_per_s * err + ryaw_rate, -c.max_yaw_rate_rad_s),
                   c.max_yaw_rate_rad_s)
        return RPYTCommand(roll, pitch, rate, u, kt * u)


# ---- timing --------------------------------------------------------------------------------------

def _time_interleaved(calls: dict[str, Callable[[int], object]], reps: int,
                      batch: int) -> dict[str, list[float]]:
    """Per measure, ``reps`` figures, each the mean per-call time (µs) of ``batch`` calls of
    call(i). The measures take turns within each repetition, so load from elsewhere on the
    machine hits them alike."""
    indices = [i % N_INPUTS for i in range(batch)]
    for call in calls.values():  # warm up
        for i in indices:
            call(i)
    out: dict[str, list[float]] = {name: [] for name in calls}
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(reps):
            for name, call in calls.items():
                start = time.perf_counter_ns()
                for i in indices:
                    call(i)
                out[name].append((time.perf_counter_ns() - start) / batch / 1e3)
                gc.collect()  # between batches, never inside one
    finally:
        if gc_was_enabled:
            gc.enable()
    return out


def _vec3(values: np.ndarray) -> tuple[float, float, float]:
    return float(values[0]), float(values[1]), float(values[2])


def _p90(values: Sequence[float]) -> float:
    return statistics.quantiles(values, n=10)[-1] if len(values) > 1 else values[0]


def _pin_to_one_core() -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return f"pinned to CPU {cpu}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=300, help="repetitions (default 300)")
    parser.add_argument("--batch", type=int, default=200, help="calls per repetition")
    parser.add_argument("--json", dest="json_file")
    parser.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    args = parser.parse_args()
    reps, batch = max(20, args.reps), max(10, args.batch)
    pinning = "not pinned (--no-pin)" if args.no_pin else _pin_to_one_core()

    rng = np.random.default_rng(0)
    starts = [rng.uniform(-5, 5, 3) for _ in range(N_INPUTS)]
    goals = [rng.uniform(-5, 5, 3) for _ in range(N_INPUTS)]
    durations = [float(rng.uniform(2.0, 10.0)) for _ in range(N_INPUTS)]
    closed = [rest_to_rest(s, g, d) for s, g, d in zip(starts, goals, durations, strict=True)]
    solved = [SolvedPoly9(s, g, d) for s, g, d in zip(starts, goals, durations, strict=True)]
    times = [float(rng.uniform(0.05, 0.95)) * d for d in durations]
    for ref, base, t in zip(closed, solved, times, strict=True):  # same answer before timing
        for ours, theirs in zip(ref.sample(t), base.sample(t), strict=True):
            assert np.allclose(ours, theirs, rtol=1e-9, atol=1e-9)

    config = AccelerationControllerConfig()
    ctrl = AccelerationController(config)
    np_ctrl = NumpyAccelerationController(config)
    states, refs, np_args = [], [], []
    for i in range(N_INPUTS):
        p, v, a = closed[i].sample(times[i])
        pos = p + rng.normal(0.0, 0.05, 3)
        vel = v + rng.normal(0.0, 0.05, 3)
        yaw, ryaw, kt = float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), 0.18
        states.append(VehicleState(_vec3(pos), _vec3(vel), yaw, thrust_gain_m_s2=kt))
        refs.append(TrackingReference.from_sample((p, v, a), ryaw, 0.0))
        np_args.append((pos, vel, yaw, p, v, a, ryaw, 0.0, kt))
        ours_cmd = ctrl.update(0.0, states[-1], refs[-1])
        np_cmd = np_ctrl.update(0.0, *np_args[-1])
        assert np.allclose([ours_cmd.roll_rad, ours_cmd.pitch_rad, ours_cmd.yaw_rate_rad_s,
                            ours_cmd.thrust_normalised],
                           [np_cmd.roll_rad, np_cmd.pitch_rad, np_cmd.yaw_rate_rad_s,
                            np_cmd.thrust_normalised], rtol=1e-12, atol=1e-12)
    accels = [(float(x), float(y), float(z)) for x, y, z in rng.normal(0.0, 2.0, (N_INPUTS, 3))]
    yaws = [float(y) for y in rng.uniform(-3, 3, N_INPUTS)]

    pokes = [poke(g, rng.normal(size=3), 0.07, 0.2) for g in goals]

    update = ctrl.update
    np_update = np_ctrl.update
    measures: dict[str, Callable[[int], object]] = {
        "poly9_build": lambda i: rest_to_rest(starts[i], goals[i], durations[i]),
        "poly9_sample": lambda i: closed[i].sample(times[i]),
        "poly9_solve_build": lambda i: SolvedPoly9(starts[i], goals[i], durations[i]),
        "poly9_solve_sample": lambda i: solved[i].sample(times[i]),
        "accel_controller": lambda i: update(0.0, states[i], refs[i]),
        "accel_controller_numpy": lambda i: np_update(0.0, *np_args[i]),
        "rpyt_from_acceleration": lambda i: rpyt_from_acceleration(accels[i], yaws[i]),
        "poke_sample": lambda i: pokes[i].sample(times[i]),
    }
    results = _time_interleaved(measures, reps, batch)

    figures: dict[str, object] = {}
    for name, values in results.items():
        figures[f"{name}_us"] = statistics.median(values)
        figures[f"{name}_p90_us"] = _p90(values)
    med = {name: statistics.median(values) for name, values in results.items()}
    build_ratio = med["poly9_build"] / med["poly9_solve_build"]
    sample_ratio = med["poly9_sample"] / med["poly9_solve_sample"]
    figures.update({
        "poly9_build_ratio_vs_solve": build_ratio,
        "poly9_sample_ratio_vs_solve": sample_ratio,
        "accel_controller_ratio_vs_numpy": med["accel_controller"]
        / med["accel_controller_numpy"],
        "poly9_build_target_us": BUILD_TARGET_US,
        "poly9_sample_target_us": SAMPLE_TARGET_US,
        "reps": reps,
        "batch": batch,
        "axes": 3,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpu": pinning,
        "env": {"OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")},
    })

    def row(label: str, name: str, note: str = "") -> tuple[str, str, str, str]:
        return (label, f"{med[name]:.2f} µs", f"{_p90(results[name]):.2f} µs", note)

    def status(name: str, target: float) -> str:
        return f"target <= {target:g} µs: {'met' if med[name] <= target else 'MISSED'}"

    rows = [
        row("poly9 build, closed form", "poly9_build", status("poly9_build", BUILD_TARGET_US)),
        row("poly9 build, numpy 10x10 solve", "poly9_solve_build",
            f"closed form is {1 / build_ratio:.1f}x faster"),
        row("poly9 sample p/v/a, closed form", "poly9_sample",
            status("poly9_sample", SAMPLE_TARGET_US)),
        row("poly9 sample p/v/a, solved coefficients", "poly9_solve_sample",
            f"closed form is {1 / sample_ratio:.1f}x faster"),
        row("AccelerationController.update (pure Python)", "accel_controller",
            "anchor: 1.6 µs pure Python"),
        row("  the same arithmetic in numpy", "accel_controller_numpy",
            "anchor: 6.3 µs numpy"),
        row("rpyt_from_acceleration", "rpyt_from_acceleration", "eq. 3-5 alone"),
        row("poke sample p/v/a", "poke_sample", "sin⁴ waveform, 3 axes"),
    ]
    print(f"bench_control: {reps} reps x {batch} calls, median and p90 per call, 3 axes; "
          f"Python {figures['python']}, numpy {figures['numpy']}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, {pinning}")
    print(f"{'measure':<46} {'median':>10} {'p90':>10}  note")
    for label, median, p90, note in rows:
        print(f"{label:<46} {median:>10} {p90:>10}  {note}")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
