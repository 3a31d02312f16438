"""The MPC (paper section III-B): the model of eq. 7 against its ODE, hover as an equilibrium,
CasADi's derivatives against finite differences, the solver of eq. 9 (monotone cost, control
bounds, IPOPT's optimum, warm start) and a closed loop through the Controller protocol."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from missionlang.control.acceleration import (
    Controller,
    RPYTCommand,
    TrackingReference,
    VehicleState,
    rpyt_from_acceleration,
)
from missionlang.control.mpc import (
    DDPSolver,
    MPCConfig,
    MPCController,
    MPCReference,
    body_rates_from_rpy_rates,
    reference_from_samples,
    reference_horizon,
    rpy_rates_from_body_rates,
)
from missionlang.control.mpc_model import (
    N_CONTROL,
    N_STATE,
    POSITION,
    RPY,
    RPY_COMMAND,
    RPY_COMMAND_RATE,
    RPY_RATE,
    THRUST,
    VELOCITY,
    QuadModelParams,
)
from missionlang.control.trajectory import rest_to_rest

G = 9.81
KT = 0.16
STEP_GOAL_M = (1.0, 0.5, 0.3)


@pytest.fixture(scope="module")
def solver() -> DDPSolver:
    return DDPSolver()


@pytest.fixture(scope="module")
def step_reference(solver: DDPSolver) -> MPCReference:
    c = solver.config
    return reference_horizon(0.0, TrackingReference(STEP_GOAL_M), c.horizon_steps, c.step_s, KT)


def _params(kt: float = KT, a_ext: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[float]:
    return [kt, *a_ext]


def _step(solver: DDPSolver, x: np.ndarray, u: np.ndarray, kt: float = KT) -> np.ndarray:
    return np.asarray(solver.functions.step(x, u, _params(kt))).ravel()


def _random_state(rng: np.random.Generator) -> np.ndarray:
    x = np.zeros(N_STATE)
    x[POSITION] = rng.uniform(-2, 2, 3)
    x[RPY] = rng.uniform(-0.4, 0.4, 3)
    x[VELOCITY] = rng.uniform(-1, 1, 3)
    x[RPY_RATE] = rng.uniform(-1, 1, 3)
    x[RPY_COMMAND] = rng.uniform(-0.4, 0.4, 3)
    return x


def _random_control(rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.uniform(40, 80), *rng.uniform(-1, 1, 3)])


# -- the model -------------------------------------------------------------------------
def test_rk4_step_matches_a_numerical_integration_of_the_ode(solver: DDPSolver) -> None:
    rng = np.random.default_rng(1)
    ode = solver.functions.ode
    h = solver.config.step_s
    for _ in range(5):
        x, u = _random_state(rng), _random_control(rng)
        p = _params(0.2, (0.3, -0.2, 0.5))
        exact = solve_ivp(lambda _t, y, u=u, p=p: np.asarray(ode(y, u, p)).ravel(), (0.0, h),
                          x, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        step = np.asarray(solver.functions.step(x, u, p)).ravel()
        # RK4's local error is O(h⁵): here below 1e-6 (the attitude loop's poles at ~4 rad/s
        # and rates of ~1 rad/s dominate it) ...
        np.testing.assert_allclose(step, exact, rtol=0, atol=1e-6)
        # ... and three orders of magnitude below an explicit Euler step's.
        euler = x + h * np.asarray(ode(x, u, p)).ravel()
        assert np.abs(step - exact).max() < 1e-3 * np.abs(euler - exact).max()


def test_ode_is_the_documented_model(solver: DDPSolver) -> None:
    rng = np.random.default_rng(2)
    m = QuadModelParams()
    x, u = _random_state(rng), _random_control(rng)
    a_ext = np.array([0.3, -0.2, 0.5])
    xdot = np.asarray(solver.functions.ode(x, u, _params(0.2, tuple(a_ext)))).ravel()
    roll, pitch, yaw = x[RPY]
    body_z = np.array([
        math.cos(roll) * math.sin(pitch) * math.cos(yaw) + math.sin(roll) * math.sin(yaw),
        math.cos(roll) * math.sin(pitch) * math.sin(yaw) - math.sin(roll) * math.cos(yaw),
        math.cos(roll) * math.cos(pitch)])
    np.testing.assert_allclose(xdot[POSITION], x[VELOCITY])
    np.testing.assert_allclose(xdot[RPY], x[RPY_RATE])
    np.testing.assert_allclose(xdot[VELOCITY],
                               0.2 * u[THRUST] * body_z + np.array([0, 0, -G]) + a_ext)
    np.testing.assert_allclose(
        xdot[RPY_RATE], np.array(m.kp_rpy_per_s2) * (x[RPY_COMMAND] - x[RPY])
        + np.array(m.kd_rpy_per_s) * (u[RPY_COMMAND_RATE] - x[RPY_RATE]))
    np.testing.assert_allclose(xdot[RPY_COMMAND], u[RPY_COMMAND_RATE])


def test_attitude_response_parameters() -> None:
    m = QuadModelParams()
    np.testing.assert_allclose(m.natural_frequency_rad_s, (4.0, 4.0, 0.1))
    np.testing.assert_allclose(m.damping_ratio[:2], (1.02125, 0.875))


@pytest.mark.parametrize("kt", [0.1, 0.16, 0.25])
@pytest.mark.parametrize("yaw", [0.0, 2.0, -3.0])
def test_hover_is_an_equilibrium(solver: DDPSolver, kt: float, yaw: float) -> None:
    x = np.zeros(N_STATE)
    x[POSITION] = (0.4, -1.2, 2.0)
    x[RPY] = (0.0, 0.0, yaw)
    x[RPY_COMMAND] = (0.0, 0.0, yaw)
    u = np.array([G / kt, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(_step(solver, x, u, kt), x, rtol=0, atol=1e-12)
    # Any other thrust is not: the thrust gain is what makes g / k_t the hover command.
    assert abs(_step(solver, x, u * 1.01, kt)[VELOCITY][2]) > 1e-4
    # An external acceleration shifts the equilibrium thrust to (g - a_z) / k_t.
    held = np.asarray(solver.functions.step(x, np.array([(G - 1.5) / kt, 0, 0, 0]),
                                            [kt, 0.0, 0.0, 1.5])).ravel()
    np.testing.assert_allclose(held, x, rtol=0, atol=1e-12)


# -- derivatives -------------------------------------------------------------------------
def _central_difference(f: Callable[[np.ndarray], np.ndarray], z: np.ndarray,
                        eps: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = eps
        cols.append((np.asarray(f(z + dz)) - np.asarray(f(z - dz))).ravel() / (2 * eps))
    return np.column_stack(cols)


def test_step_jacobians_match_finite_differences(solver: DDPSolver) -> None:
    rng = np.random.default_rng(3)
    for _ in range(3):
        x, u = _random_state(rng), _random_control(rng)
        a, b = (np.asarray(m) for m in solver.functions.step_jacobians(x, u, _params()))
        fd_a = _central_difference(lambda z, u=u: _step(solver, z, u), x)
        fd_b = _central_difference(lambda z, x=x: _step(solver, x, z), u)
        np.testing.assert_allclose(a, fd_a, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(b, fd_b, rtol=1e-6, atol=1e-8)


def test_batched_derivatives_match_finite_differences(solver: DDPSolver,
                                                      step_reference: MPCReference) -> None:
    """The mapped function the solver uses: augmented [B S, A] and the cost's gradient and
    Hessian in the scaled controls, for every stage at once."""
    rng = np.random.default_rng(4)
    fn = solver.functions
    n = fn.horizon_steps
    xs = np.array([_random_state(rng) for _ in range(n)])
    us = np.array([_random_control(rng) for _ in range(n)])
    kt, mu = 0.18, 1e-3
    ab, lz = fn.derivatives(xs.T, us.T, step_reference.states[:n].T,
                            step_reference.controls.T, _params(kt), mu)
    ab = np.asarray(ab).reshape(16, n, 20)
    lz = np.asarray(lz).reshape(20, n, 20)
    scale = np.array([G / kt, 1, 1, 1])
    for k in (0, 17, n - 1):
        x, u = xs[k], us[k]
        xr, ur = step_reference.states[k], step_reference.controls[k]

        def f(z: np.ndarray) -> np.ndarray:  # z = (ũ, x)
            return np.asarray(fn.step(z[4:], scale * z[:4], _params(kt))).ravel()

        def cost(z: np.ndarray, xr: np.ndarray = xr, ur: np.ndarray = ur) -> float:
            return float(fn.stage_cost(z[4:], scale * z[:4], xr, ur, _params(kt)))

        z = np.concatenate([u / scale, x])
        jac = _central_difference(f, z)
        np.testing.assert_allclose(ab[:15, k, :19], jac, rtol=1e-6, atol=1e-7)
        np.testing.assert_array_equal(ab[15, k, :], np.eye(20)[19])
        np.testing.assert_array_equal(ab[:15, k, 19], 0.0)
        grad = _central_difference(lambda zz: np.array([cost(zz)]), z).ravel()
        np.testing.assert_allclose(lz[:19, k, 19], grad, rtol=1e-6, atol=1e-7)
        hess = _central_difference(
            lambda zz: _central_difference(lambda z3: np.array([cost(z3)]), zz, 1e-4).ravel(),
            z, 1e-4)
        expected = hess + np.diag([mu] * 4 + [0.0] * 15)
        np.testing.assert_allclose(lz[:19, k, :19], expected, rtol=1e-5, atol=1e-7)


def test_terminal_derivatives_match_finite_differences(solver: DDPSolver) -> None:
    rng = np.random.default_rng(5)
    fn = solver.functions
    x, xr = _random_state(rng), _random_state(rng)
    p_n = np.asarray(fn.terminal_derivatives(x, xr))
    grad = _central_difference(lambda z: np.array([float(fn.terminal_cost(z, xr))]), x).ravel()
    np.testing.assert_allclose(p_n[:15, 15], grad, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(p_n[:15, :15], np.diag(solver.config.terminal_weights))


def test_trajectory_cost_is_eq_8_in_the_original_scaling(solver: DDPSolver,
                                                        step_reference: MPCReference) -> None:
    rng = np.random.default_rng(6)
    c = solver.config
    n, h = c.horizon_steps, c.step_s
    xs = np.array([_random_state(rng) for _ in range(n + 1)])
    us = np.array([_random_control(rng) for _ in range(n)])
    q, qf = np.array(c.state_weights), np.array(c.terminal_weights)
    r = np.array(c.control_weights) * np.array([(KT / G) ** 2, 1, 1, 1])
    e = xs - step_reference.states
    du = us - step_reference.controls
    expected = (h / 2 * (np.sum(e[:n] ** 2 * q) + np.sum(du ** 2 * r))
                + 0.5 * np.sum(e[n] ** 2 * qf))
    assert solver.cost(xs, us, step_reference, KT) == pytest.approx(expected, rel=1e-12)


# -- references and kinematics --------------------------------------------------------------
def test_reference_attitude_is_the_acceleration_controllers() -> None:
    rng = np.random.default_rng(7)
    acc = rng.uniform(-3, 3, (21, 3))
    yaw = rng.uniform(-math.pi, math.pi, 21)
    ref = reference_from_samples(np.zeros((21, 3)), np.zeros((21, 3)), acc, yaw,
                                 np.zeros(21), KT)
    for i in range(20):
        roll, pitch, thrust = rpyt_from_acceleration(acc[i], yaw[i])
        assert ref.states[i, RPY.start] == pytest.approx(roll, abs=1e-12)
        assert ref.states[i, RPY.start + 1] == pytest.approx(pitch, abs=1e-12)
        assert ref.controls[i, THRUST] == pytest.approx(thrust / KT, rel=1e-12)


def test_body_rate_conversion_round_trips() -> None:
    rng = np.random.default_rng(8)
    for _ in range(10):
        roll, pitch = rng.uniform(-0.6, 0.6, 2)
        rates = tuple(rng.uniform(-2, 2, 3))
        back = rpy_rates_from_body_rates(roll, pitch, body_rates_from_rpy_rates(roll, pitch,
                                                                                rates))
        np.testing.assert_allclose(back, rates, atol=1e-12)


def test_horizon_extrapolates_an_instant_reference() -> None:
    ref = TrackingReference((1.0, 2.0, 3.0), (0.5, 0.0, -0.2), (0.0, 0.4, 0.0), yaw_rad=3.1,
                            yaw_rate_rad_s=0.1)
    hz = reference_horizon(0.0, ref, 10, 0.02, KT, yaw_origin_rad=-3.1)
    tau = 0.2
    np.testing.assert_allclose(hz.states[10, POSITION],
                               (1.0 + 0.5 * tau, 2.0 + 0.2 * tau * tau, 3.0 - 0.2 * tau))
    # Yaw unwrapped to within π of the vehicle's: 3.1 seen from -3.1 is -3.1832.
    assert hz.states[0, RPY.start + 2] == pytest.approx(3.1 - 2 * math.pi)
    assert hz.states[10, RPY.start + 2] == pytest.approx(3.1 - 2 * math.pi + 0.1 * tau)


def test_config_rejects_invalid_settings() -> None:
    with pytest.raises(ValueError, match="horizon_steps"):
        MPCConfig(horizon_steps=0)
    with pytest.raises(ValueError, match="control_weights"):
        MPCConfig(control_weights=(6.0, 0.0, 4.0, 4.0))
    with pytest.raises(ValueError, match="thrust range"):
        MPCConfig(min_thrust_normalised=80.0, max_thrust_normalised=40.0)
    with pytest.raises(ValueError, match="kp_rpy"):
        QuadModelParams(kp_rpy_per_s2=(16.0, -1.0, 0.01))
    with pytest.raises(ValueError, match="look_ahead"):
        MPCConfig(look_ahead_steps=50)


# -- the solver --------------------------------------------------------------------------
def test_solver_lowers_the_cost_monotonically_within_the_bounds(
        solver: DDPSolver, step_reference: MPCReference) -> None:
    c = solver.config
    sol = solver.solve(np.zeros(N_STATE), step_reference, KT, max_iterations=30)
    history = np.array(sol.cost_history)
    assert len(history) >= 3
    assert np.all(np.diff(history) < 0.0)
    assert sol.cost == history[-1] < 0.75 * history[0]
    assert sol.converged
    assert np.all(sol.controls >= c.control_lower - 1e-12)
    assert np.all(sol.controls <= c.control_upper + 1e-12)
    # The step saturates the controls at the start: the box is exercised, not idle.
    at_bound = np.isclose(sol.controls, c.control_lower) | np.isclose(sol.controls,
                                                                      c.control_upper)
    assert at_bound[:5].any()
    # The states are a rollout of the controls (eq. 9's constraint holds exactly).
    for k in range(c.horizon_steps):
        np.testing.assert_allclose(sol.states[k + 1], _step(solver, sol.states[k],
                                                            sol.controls[k]), atol=1e-12)


def test_solver_reaches_ipopts_optimum(solver: DDPSolver, step_reference: MPCReference) -> None:
    """The same problem through CasADi + IPOPT (exact Hessian): same optimal cost."""
    import casadi as ca  # type: ignore[import-untyped]

    c = solver.config
    fn = solver.functions
    n = c.horizon_steps
    xs = [ca.MX.sym(f"x{k}", N_STATE) for k in range(n + 1)]
    us = [ca.MX.sym(f"u{k}", N_CONTROL) for k in range(n)]
    p = _params()
    cost = fn.terminal_cost(xs[n], step_reference.states[n])
    gaps = [xs[0]]
    for k in range(n):
        cost += fn.stage_cost(xs[k], us[k], step_reference.states[k],
                              step_reference.controls[k], p)
        gaps.append(xs[k + 1] - fn.step(xs[k], us[k], p))
    w = ca.vertcat(*xs, *us)
    lbx = np.concatenate([np.full(N_STATE * (n + 1), -np.inf), np.tile(c.control_lower, n)])
    ubx = np.concatenate([np.full(N_STATE * (n + 1), np.inf), np.tile(c.control_upper, n)])
    w0 = np.concatenate([np.zeros(N_STATE * (n + 1)), step_reference.controls.ravel()])
    nlp = ca.nlpsol("ipopt", "ipopt", {"x": w, "f": cost, "g": ca.vertcat(*gaps)},
                    {"expand": True, "print_time": False,
                     "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10}})
    res = nlp(x0=w0, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
    assert nlp.stats()["success"]
    ours = DDPSolver(MPCConfig(min_cost_decrease=1e-10)).solve(
        np.zeros(N_STATE), step_reference, KT, max_iterations=200)
    assert ours.cost == pytest.approx(float(res["f"]), rel=1e-7)
    u_ipopt = np.asarray(res["x"]).ravel()[N_STATE * (n + 1):].reshape(n, N_CONTROL)
    np.testing.assert_allclose(ours.controls[0], u_ipopt[0], atol=1e-3)


def test_warm_start_by_shifting_reduces_iterations(solver: DDPSolver,
                                                   step_reference: MPCReference) -> None:
    first = solver.solve(np.zeros(N_STATE), step_reference, KT)
    x1 = _step(solver, np.zeros(N_STATE), first.controls[0])
    shifted = np.vstack([first.controls[1:], first.controls[-1:]])
    cold = solver.solve(x1, step_reference, KT)
    warm = solver.solve(x1, step_reference, KT, initial_controls=shifted)
    assert warm.iterations < cold.iterations
    assert warm.cost_history[0] < cold.cost_history[0]
    assert warm.cost == pytest.approx(cold.cost, rel=1e-3)


def test_iteration_limit_and_stopping_rule(solver: DDPSolver,
                                           step_reference: MPCReference) -> None:
    c = solver.config
    limited = solver.solve(np.zeros(N_STATE), step_reference, KT)
    assert limited.iterations <= c.max_iterations == 10
    full = solver.solve(np.zeros(N_STATE), step_reference, KT, max_iterations=100)
    assert full.converged
    # It stopped on the first iteration that lowered the cost by less than 1e-2.
    drops = -np.diff(full.cost_history)
    assert drops[-1] < c.min_cost_decrease <= drops[:-1].min()


# -- the controller ----------------------------------------------------------------------
def _vehicle_state(x: np.ndarray, kt: float = KT) -> VehicleState:
    roll, pitch, yaw = x[RPY]
    wrapped = math.remainder(yaw, 2 * math.pi)
    return VehicleState(position_m=tuple(x[POSITION]), velocity_m_s=tuple(x[VELOCITY]),
                        yaw_rad=wrapped, roll_rad=roll, pitch_rad=pitch,
                        angular_velocity_rad_s=body_rates_from_rpy_rates(roll, pitch,
                                                                         x[RPY_RATE]),
                        thrust_gain_m_s2=kt)


def _plant_control(x: np.ndarray, cmd: RPYTCommand, h: float) -> np.ndarray:
    """The model's control that makes its commanded angles reach the command in one step."""
    return np.array([cmd.thrust_normalised, (cmd.roll_rad - x[RPY_COMMAND][0]) / h,
                     (cmd.pitch_rad - x[RPY_COMMAND][1]) / h, cmd.yaw_rate_rad_s])


def test_controller_is_a_controller_and_tracks_a_position_step(solver: DDPSolver) -> None:
    ctrl = MPCController()
    assert isinstance(ctrl, Controller)
    h = ctrl.config.step_s
    ref = TrackingReference(STEP_GOAL_M)
    x = np.zeros(N_STATE)
    goal = np.array(STEP_GOAL_M)
    errors = []
    for k in range(60):
        cmd = ctrl.update(k * h, _vehicle_state(x), ref)
        assert isinstance(cmd, RPYTCommand)
        assert 40.0 <= cmd.thrust_normalised <= 80.0
        assert cmd.thrust_m_s2 == pytest.approx(KT * cmd.thrust_normalised)
        assert ctrl.last_solution is not None
        assert ctrl.last_solution.iterations <= (100 if k == 0 else 10)
        x = _step(solver, x, _plant_control(x, cmd, h))
        errors.append(np.linalg.norm(x[POSITION] - goal))
    e0 = np.linalg.norm(goal)
    # 1.2 s into a 1.2 m step: well on the way, still closing, and no overshoot per axis.
    assert errors[-1] < 0.45 * e0
    assert np.all(np.diff(errors[10:]) < 0.0)
    assert np.all(x[POSITION] <= goal + 1e-3)
    # The controller's own prediction agrees with the plant (same model): x0 was rebuilt
    # exactly from VehicleState and its command memory.
    assert ctrl.last_solution is not None
    np.testing.assert_allclose(ctrl.last_solution.states[1], x, atol=1e-9)


def test_controller_follows_a_previewed_trajectory(solver: DDPSolver) -> None:
    ctrl = MPCController()
    h = ctrl.config.step_s
    traj = rest_to_rest((0.0, 0.0, 0.0), (0.6, -0.4, 0.2), 1.5)
    ctrl.set_trajectory(traj)
    x = np.zeros(N_STATE)
    worst = 0.0
    for k in range(100):
        t = k * h
        p, v, a = traj.sample(t)
        cmd = ctrl.update(t, _vehicle_state(x), TrackingReference.from_sample((p, v, a)))
        x = _step(solver, x, _plant_control(x, cmd, h))
        worst = max(worst, float(np.linalg.norm(x[POSITION] - traj.sample(t + h)[0])))
    assert worst < 0.05
    np.testing.assert_allclose(x[POSITION], (0.6, -0.4, 0.2), atol=0.02)


def test_controller_turns_the_short_way_across_pi(solver: DDPSolver) -> None:
    ctrl = MPCController()
    x = np.zeros(N_STATE)
    x[RPY.start + 2] = x[RPY_COMMAND.start + 2] = 3.05
    cmd = ctrl.update(0.0, _vehicle_state(x), TrackingReference((0.0, 0.0, 0.0), yaw_rad=-3.05))
    # -3.05 is 0.18 rad counter-clockwise of 3.05: a positive, small yaw rate.
    assert 0.0 < cmd.yaw_rate_rad_s <= 1.0


def test_controller_uses_the_thrust_gain_estimate(solver: DDPSolver) -> None:
    for kt in (0.14, 0.2):
        ctrl = MPCController()
        state = _vehicle_state(np.zeros(N_STATE), kt)
        cmd = ctrl.update(0.0, state, TrackingReference((0.0, 0.0, 0.0)))
        assert cmd.thrust_normalised == pytest.approx(G / kt, rel=1e-6)
        assert abs(cmd.roll_rad) < 1e-9 and abs(cmd.pitch_rad) < 1e-9


def test_controller_rejects_time_going_backwards() -> None:
    ctrl = MPCController()
    state = _vehicle_state(np.zeros(N_STATE))
    ctrl.update(1.0, state, TrackingReference((0.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="backwards"):
        ctrl.update(0.5, state, TrackingReference((0.0, 0.0, 0.0)))
