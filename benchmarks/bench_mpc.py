"""MPC speed and quality: one optimal-control problem solved by ours (numpy Gauss-Newton DDP
with CasADi derivatives, missionlang.control.mpc), by CasADi + IPOPT and by CasADi + fatrop,
side by side in one run on one core.

    python benchmarks/bench_mpc.py [--runs 3] [--json FILE]

The problem is identical for all three: the 15-state, 4-control model and the cost of
missionlang.control.mpc_model (the same CasADi functions: RK4 step, stage and terminal cost),
the default MPCConfig (N = 50, h = 0.02 s, thrust command in [40, 80], commanded-angle rates in
±1 rad/s, the original's weights), k_t = 0.16, starting at hover at the origin and tracking a
step to (1.0, 0.5, 0.3) m for a 60-step closed loop on the model. Each solver is initialised
once at the start state (untimed, as the original's MPC connector does on initialize with 100
iterations, aa §6.9; its time is reported as *_init_ms), then every timed step is warm started
from the previous solution shifted by one step (IPOPT: primal and dual values with
warm_start_init_point; fatrop: primal and constraint multipliers). The applied first control
moves the model; the closed-loop cost is eq. 8's stage cost summed over the 60 applied steps
plus the terminal cost of the last state, so no solver gains by stopping early.

Keys written with --json: ours_median_ms, ours_p99_ms, ipopt_median_ms, fatrop_median_ms,
ratio_vs_ipopt (median ours / median IPOPT), cost_ratio_vs_ipopt (closed-loop cost ours /
IPOPT), plus p90/p99/max, iteration counts, the fatrop ratios, the init solves and the
conditions. Step times are pooled over --runs interleaved repetitions of the closed loop.
"""

from __future__ import annotations

import os

# One core, one thread: set before numpy/casadi load their BLAS.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src"))

from missionlang.control.acceleration import TrackingReference  # noqa: E402
from missionlang.control.mpc import (  # noqa: E402
    DDPSolver,
    MPCConfig,
    MPCReference,
    reference_horizon,
)
from missionlang.control.mpc_model import N_CONTROL, N_STATE, ModelFunctions  # noqa: E402

KT = 0.16
GOAL_M = (1.0, 0.5, 0.3)
STEPS = 60
INIT_ITERATIONS = 100  # the original's connector on initialize (aa §6.9)
IPOPT_OPTIONS = {"print_level": 0, "sb": "yes", "warm_start_init_point": "yes",
                 "mu_init": 1e-3, "mu_strategy": "adaptive"}
FATROP_OPTIONS = {"print_level": 0}


class Ours:
    name = "ours"

    def __init__(self, config: MPCConfig, ref: MPCReference) -> None:
        self.solver = DDPSolver(config)
        self.ref = ref
        self.controls: np.ndarray | None = None
        self.iterations: list[int] = []

    def initialise(self, x0: np.ndarray) -> None:
        sol = self.solver.solve(x0, self.ref, KT, max_iterations=INIT_ITERATIONS)
        self.controls = sol.controls
        self.iterations = []

    def step(self, x: np.ndarray) -> np.ndarray:
        sol = self.solver.solve(x, self.ref, KT, initial_controls=self.controls)
        self.iterations.append(sol.iterations)
        self.controls = np.vstack([sol.controls[1:], sol.controls[-1:]])
        return sol.controls[0]


class CasadiNlp:
    """Multiple shooting in stage order (x0, u0, x1, u1, ..., xN), as fatrop's structure
    detection needs: gaps x_{k+1} - f(x_k, u_k) = 0 and x_0 = x_init as constraints, the box
    on u as variable bounds. The parameter vector carries x_init."""

    def __init__(self, plugin: str, fn: ModelFunctions, config: MPCConfig,
                 ref: MPCReference) -> None:
        import casadi as ca  # type: ignore[import-untyped]

        self.name = plugin
        n = config.horizon_steps
        self.n = n
        nx, nu = N_STATE, N_CONTROL
        xs = [ca.MX.sym(f"x{k}", nx) for k in range(n + 1)]
        us = [ca.MX.sym(f"u{k}", nu) for k in range(n)]
        x_init = ca.MX.sym("x_init", nx)
        p = [KT, 0.0, 0.0, 0.0]
        w: list[Any] = []
        g: list[Any] = [xs[0] - x_init]
        cost = 0
        for k in range(n):
            w += [xs[k], us[k]]
            cost += fn.stage_cost(xs[k], us[k], ref.states[k], ref.controls[k], p)
            g.append(xs[k + 1] - fn.step(xs[k], us[k], p))
        w.append(xs[n])
        cost += fn.terminal_cost(xs[n], ref.states[n])
        nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g), "p": x_init}
        lbx, ubx = [], []
        for _ in range(n):
            lbx += [-np.inf] * nx + list(config.control_lower)
            ubx += [np.inf] * nx + list(config.control_upper)
        self.lbx = np.array(lbx + [-np.inf] * nx)
        self.ubx = np.array(ubx + [np.inf] * nx)
        self.ng = nx * (n + 1)
        if plugin == "ipopt":
            opts: dict[str, Any] = {"expand": True, "print_time": False,
                                    "ipopt": dict(IPOPT_OPTIONS)}
        else:
            opts = {"expand": True, "print_time": False, "structure_detection": "auto",
                    "equality": [True] * self.ng, "fatrop": dict(FATROP_OPTIONS)}
        self.solver = ca.nlpsol(plugin, plugin, nlp, opts)
        self.nw = (nx + nu) * n + nx
        guess = np.zeros((n + 1, nx + nu))
        guess[:n, nx:] = ref.controls
        self.hover_guess = guess.ravel()[:self.nw]
        self.iterations: list[int] = []

    def _solve(self, x: np.ndarray) -> np.ndarray:
        args: dict[str, Any] = {"x0": self.w0, "p": x, "lbx": self.lbx, "ubx": self.ubx,
                                "lbg": 0.0, "ubg": 0.0}
        if self.lam_g is not None:
            args["lam_g0"] = self.lam_g
            if self.name == "ipopt":
                args["lam_x0"] = self.lam_x
        res = self.solver(**args)
        stats = self.solver.stats()
        if not stats["success"]:
            raise SystemExit(f"{self.name} failed: {stats.get('return_status')}")
        self.iterations.append(int(stats["iter_count"]))
        w = np.asarray(res["x"]).ravel()
        lam_x = np.asarray(res["lam_x"]).ravel()
        lam_g = np.asarray(res["lam_g"]).ravel()
        # Shift by one stage; the last stage repeats.
        stage = N_STATE + N_CONTROL

        def shift(v: np.ndarray, width: int) -> np.ndarray:
            padded = np.concatenate([v, np.zeros(-len(v) % width)]).reshape(-1, width)
            return np.vstack([padded[1:], padded[-1:]]).ravel()[:len(v)]

        self.last = (w, lam_x, lam_g)
        self.w0 = shift(w, stage)
        self.lam_x = shift(lam_x, stage)
        self.lam_g = shift(lam_g, N_STATE)
        return w[N_STATE:stage]

    def initialise(self, x0: np.ndarray) -> None:
        self.w0 = self.hover_guess.copy()
        self.lam_x: np.ndarray | None = None
        self.lam_g: np.ndarray | None = None
        self._solve(x0)
        # The initialisation solved the problem at step 0's own time: start unshifted.
        self.w0, self.lam_x, self.lam_g = self.last
        self.iterations = []

    def step(self, x: np.ndarray) -> np.ndarray:
        return self._solve(x)


def closed_loop(runner: Any, fn: ModelFunctions, ref: MPCReference,
                x0: np.ndarray) -> tuple[list[float], float, float]:
    """(step times in s, closed-loop cost, init time in s)."""
    p = [KT, 0.0, 0.0, 0.0]
    start = time.perf_counter()
    runner.initialise(x0)
    init_s = time.perf_counter() - start
    x = x0.copy()
    times, cost = [], 0.0
    for _ in range(STEPS):
        start = time.perf_counter()
        u = runner.step(x)
        times.append(time.perf_counter() - start)
        # The waypoint reference is the same at every time: stage 0's is the one at t_k.
        cost += float(fn.stage_cost(x, u, ref.states[0], ref.controls[0], p))
        x = np.asarray(fn.step(x, u, p)).ravel()
    cost += float(fn.terminal_cost(x, ref.states[-1]))
    return times, cost, init_s


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--json", dest="json_file")
    args = parser.parse_args()
    runs = max(1, args.runs)
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        affinity = f"cpu {cpu}"
    except (AttributeError, OSError):  # not Linux
        affinity = "not pinned"

    import casadi as ca

    config = MPCConfig()
    n = config.horizon_steps
    ref = reference_horizon(0.0, TrackingReference(GOAL_M), n, config.step_s, KT)
    fn = DDPSolver(config).functions
    x0 = np.zeros(N_STATE)
    runners: list[Any] = [Ours(config, ref), CasadiNlp("ipopt", fn, config, ref)]
    has_fatrop = bool(ca.has_nlpsol("fatrop"))
    if has_fatrop:
        runners.append(CasadiNlp("fatrop", fn, config, ref))

    times: dict[str, list[float]] = {r.name: [] for r in runners}
    init: dict[str, list[float]] = {r.name: [] for r in runners}
    costs: dict[str, list[float]] = {r.name: [] for r in runners}
    iterations: dict[str, list[int]] = {r.name: [] for r in runners}
    for _ in range(runs):  # interleaved, so load on the machine hits every solver alike
        for r in runners:
            t, c, i = closed_loop(r, fn, ref, x0)
            times[r.name] += t
            costs[r.name].append(c)
            init[r.name].append(i)
            iterations[r.name] += r.iterations

    def ms(name: str, q: float | None = None) -> float | None:
        if name not in times:
            return None
        values = times[name]
        return 1e3 * (statistics.median(values) if q is None else _pct(values, q))

    figures: dict[str, Any] = {
        "ours_median_ms": ms("ours"),
        "ours_p90_ms": ms("ours", 90),
        "ours_p99_ms": ms("ours", 99),
        "ours_max_ms": ms("ours", 100),
        "ipopt_median_ms": ms("ipopt"),
        "ipopt_p99_ms": ms("ipopt", 99),
        "fatrop_median_ms": ms("fatrop"),
        "fatrop_p99_ms": ms("fatrop", 99),
    }
    figures["ratio_vs_ipopt"] = figures["ours_median_ms"] / figures["ipopt_median_ms"]
    figures["ratio_vs_fatrop"] = (figures["ours_median_ms"] / figures["fatrop_median_ms"]
                                  if has_fatrop else None)
    cost = {name: statistics.median(v) for name, v in costs.items()}
    figures["ours_cost"] = cost["ours"]
    figures["ipopt_cost"] = cost["ipopt"]
    figures["fatrop_cost"] = cost.get("fatrop")
    figures["cost_ratio_vs_ipopt"] = cost["ours"] / cost["ipopt"]
    figures["cost_ratio_vs_fatrop"] = cost["ours"] / cost["fatrop"] if has_fatrop else None
    for name in times:
        figures[f"{name}_iterations_mean"] = statistics.fmean(iterations[name])
        figures[f"{name}_iterations_max"] = max(iterations[name])
        figures[f"{name}_init_ms"] = 1e3 * statistics.median(init[name])
    figures["conditions"] = {
        "steps": STEPS, "runs": runs, "horizon_steps": n, "step_s": config.step_s,
        "thrust_gain_m_s2": KT, "goal_m": GOAL_M, "start": "hover at the origin",
        "control_lower": config.control_lower.tolist(),
        "control_upper": config.control_upper.tolist(),
        "ours": f"max_iterations {config.max_iterations}, min_cost_decrease "
                f"{config.min_cost_decrease}, mu {config.regularisation}; init "
                f"{INIT_ITERATIONS} iterations",
        "ipopt_options": IPOPT_OPTIONS, "fatrop_options": FATROP_OPTIONS,
        "casadi": ca.__version__, "python": platform.python_version(),
        "machine": platform.machine(), "affinity": affinity,
        "env": {v: os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")},
    }

    def fmt(value: float | None, unit: str = " ms", digits: int = 2) -> str:
        return "n/a" if value is None else f"{value:.{digits}f}{unit}"

    rows = [
        ("ours (numpy DDP + CasADi derivatives)", fmt(figures["ours_median_ms"]),
         fmt(figures["ours_p99_ms"]), f"target p99 < 10 ms; max {fmt(figures['ours_max_ms'])}"),
        ("CasADi + IPOPT (exact Hessian, warm)", fmt(figures["ipopt_median_ms"]),
         fmt(figures["ipopt_p99_ms"]), ""),
        ("CasADi + fatrop (warm)", fmt(figures["fatrop_median_ms"]),
         fmt(figures["fatrop_p99_ms"]), "" if has_fatrop else "fatrop plugin not available"),
        ("ratio_vs_ipopt (median)", fmt(figures["ratio_vs_ipopt"], "", 3), "",
         "target <= 0.33"),
        ("ratio_vs_fatrop (median)", fmt(figures["ratio_vs_fatrop"], "", 3), "",
         "stretch < 1"),
        ("cost_ratio_vs_ipopt (closed loop)", fmt(figures["cost_ratio_vs_ipopt"], "", 6), "",
         "target <= 1.02"),
        ("cost_ratio_vs_fatrop (closed loop)", fmt(figures["cost_ratio_vs_fatrop"], "", 6), "",
         ""),
    ]
    print(f"bench_mpc: {STEPS}-step closed loop x {runs} runs, N = {n}, h = "
          f"{config.step_s} s, {affinity}; median and p99 per MPC step")
    print(f"{'measure':<40} {'median':>10} {'p99':>10}  note")
    for name, med, p99, note in rows:
        print(f"{name:<40} {med:>10} {p99:>10}  {note}")
    its = ", ".join(f"{name} {figures[f'{name}_iterations_mean']:.1f} "
                    f"(max {figures[f'{name}_iterations_max']})" for name in times)
    inits = ", ".join(f"{name} {figures[f'{name}_init_ms']:.1f} ms" for name in times)
    print(f"iterations per step: {its}")
    print(f"untimed initial solve at the start state: {inits}")
    print("closed-loop cost: " + ", ".join(f"{name} {cost[name]:.6f}" for name in cost))
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
