"""The MPC's prediction model and cost as CasADi functions (paper section III-B, eq. 7-8).

Owns the 15-state, 4-control quadrotor model of the paper's ref. [26] (Garimella, Sheckells and
Kobilarov, ICRA 2017) as the original implements it (GCOP ``QuadCasadiSystem``, aa §6.9): the
state and control layout, the continuous ODE, its RK4 discretisation, the quadratic tracking
cost of eq. 8 in the original's scaling (GCOP ``LqCost``), and the batched derivative functions
the stagewise-Newton solver in :mod:`missionlang.control.mpc` evaluates. docs/mpc.md writes the
equations out and cites every number.

State x (15):  position p (m), roll/pitch/yaw ξ (rad), velocity v (m/s), Euler-angle rates ξ̇
(rad/s), commanded roll/pitch/yaw ξ_d (rad). Control u (4): thrust command u_t (the autopilot's
normalised 0-100 command of eq. 10) and commanded Euler-angle rates ξ̇_d (rad/s). Parameters
(4): the thrust gain k_t (m/s² per unit of command, eq. 10) and an external acceleration
a_ext (m/s², world frame; the contact-force estimate of eq. 15).

    ṗ = v
    ξ̇ = ξ̇                       (the rates are states)
    v̇ = k_t u_t R(ξ) e3 + g + a_ext,               g = (0, 0, −9.81) m/s²
    ξ̈ = K_p (ξ_d − ξ) + K_d (ξ̇_d − ξ̇)              (second-order attitude response)
    ξ̇_d = u_{1:4}

The layout constants and :class:`QuadModelParams` need nothing heavy; CasADi is imported inside
:func:`build_functions` only, with an install hint if it is missing. Imports the standard
library and :mod:`missionlang.control.config`; must not import numpy-level solver code
(:mod:`missionlang.control.mpc`), the interpreter, the runner, the adapters or the CLI.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from missionlang.control.config import GRAVITY_M_S2

__all__ = [
    "N_CONTROL",
    "N_PARAM",
    "N_STATE",
    "PARAM_A_EXT",
    "PARAM_KT",
    "POSITION",
    "RPY",
    "RPY_COMMAND",
    "RPY_COMMAND_RATE",
    "RPY_RATE",
    "THRUST",
    "VELOCITY",
    "ModelFunctions",
    "QuadModelParams",
    "build_functions",
]

# State layout (slices, so no code indexes the state by a bare number).
POSITION = slice(0, 3)
RPY = slice(3, 6)
VELOCITY = slice(6, 9)
RPY_RATE = slice(9, 12)
RPY_COMMAND = slice(12, 15)
N_STATE = 15
# Control layout.
THRUST = 0
RPY_COMMAND_RATE = slice(1, 4)
N_CONTROL = 4
# Parameter layout.
PARAM_KT = 0
PARAM_A_EXT = slice(1, 4)
N_PARAM = 4


def _check_triple(name: str, values: Sequence[float], *, positive: bool) -> None:
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} must be three finite numbers, got {values!r}")
    if positive and not all(v > 0 for v in values):
        raise ValueError(f"{name} must be positive, got {values!r}")


@dataclass(frozen=True)
class QuadModelParams:
    """Attitude-response gains and discretisation of the prediction model.

    The gains are the original's quad-MPC defaults (aa §6.9 and §7.1: kp_roll = kp_pitch = 16,
    kp_yaw fixed at 0.01 in ``DDPQuadMPCController::loadQuadParameters``; kd 8.17, 7.0, 3.33).
    As a second-order response ξ̈ + K_d ξ̇ + K_p ξ = K_p ξ_d (for ξ̇_d = 0) they are a natural
    frequency ω_n = √K_p = 4 rad/s for roll and pitch with damping ζ = K_d / (2 ω_n) = 1.02
    (roll) and 0.875 (pitch); yaw (K_p 0.01, K_d 3.33) is in effect a first-order yaw-rate
    response with time constant 1 / 3.33 = 0.30 s.
    """

    # 1/s², aa §6.9 kp_rpy = (16, 16, 0.01).
    kp_rpy_per_s2: tuple[float, float, float] = (16.0, 16.0, 0.01)
    # 1/s, aa §6.9 kd_rpy = (8.17, 7.0, 3.33).
    kd_rpy_per_s: tuple[float, float, float] = (8.17, 7.0, 3.33)
    # aa §7.1 DDP defaults h 0.02: the step of the RK4 discretisation (the original's own
    # step is a semi-implicit Euler/trapezoid of the same ODE; the issue asks for RK4).
    step_s: float = 0.02
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        _check_triple("kp_rpy_per_s2", self.kp_rpy_per_s2, positive=True)
        _check_triple("kd_rpy_per_s", self.kd_rpy_per_s, positive=True)
        if not (math.isfinite(self.step_s) and self.step_s > 0):
            raise ValueError(f"step_s must be positive and finite, got {self.step_s!r}")
        if not (math.isfinite(self.gravity_m_s2) and self.gravity_m_s2 > 0):
            raise ValueError(f"gravity_m_s2 must be positive, got {self.gravity_m_s2!r}")

    @property
    def natural_frequency_rad_s(self) -> tuple[float, float, float]:
        """ω_n = √K_p per axis."""
        kr, kp, ky = self.kp_rpy_per_s2
        return math.sqrt(kr), math.sqrt(kp), math.sqrt(ky)

    @property
    def damping_ratio(self) -> tuple[float, float, float]:
        """ζ = K_d / (2 √K_p) per axis."""
        (kpr, kpp, kpy), (kdr, kdp, kdy) = self.kp_rpy_per_s2, self.kd_rpy_per_s
        return (kdr / (2.0 * math.sqrt(kpr)), kdp / (2.0 * math.sqrt(kpp)),
                kdy / (2.0 * math.sqrt(kpy)))


@dataclass(frozen=True)
class ModelFunctions:
    """The CasADi functions of one (model, cost weights, horizon) combination.

    Single-stage functions (column vectors):

    * ``ode(x, u, p) -> ẋ``, ``step(x, u, p) -> x⁺`` (one RK4 step of h),
      ``step_jacobians(x, u, p) -> (A, B)`` with A = ∂x⁺/∂x, B = ∂x⁺/∂u;
    * ``stage_cost(x, u, x_ref, u_ref, p) -> ℓ`` and ``terminal_cost(x, x_ref) -> ℓ_N``.

    Horizon functions (matrices with one column per stage, as CasADi's ``map`` lays them out,
    which is row-major ``(stages, n)`` memory for numpy):

    * ``derivatives(X, U, X_ref, U_ref, p, mu) -> (AB, L)``: per stage the augmented
      Jacobian and the augmented cost Hessian of the solver's Riccati recursion (see
      :func:`build_functions`);
    * ``terminal_derivatives(x_N, x_ref_N) -> P_N`` (16 × 16);
    * ``trajectory_cost(X, U, X_ref, U_ref, p) -> J`` (eq. 8 over the whole horizon).
    """

    ode: Any
    step: Any
    step_jacobians: Any
    stage_cost: Any
    terminal_cost: Any
    derivatives: Any
    terminal_derivatives: Any
    trajectory_cost: Any
    horizon_steps: int
    params: QuadModelParams


def build_functions(params: QuadModelParams, state_weights: Sequence[float],
                    terminal_weights: Sequence[float], control_weights: Sequence[float],
                    horizon_steps: int) -> ModelFunctions:
    """Build the model and cost functions (CasADi ``SX``, so every function is a flat
    expression graph; the batched ones are ``map`` ped over the horizon and expanded).

    Cost (eq. 8 in the original's GCOP ``LqCost`` scaling, which its ``min_cost_decrease``
    threshold refers to):

        J = ½ e_Nᵀ Q_f e_N + Σ_{i<N} (h/2) (e_iᵀ Q e_i + (u_i − ū_i)ᵀ R(k_t) (u_i − ū_i)),

    e_i = x_i − x̄_i, Q = diag(state_weights), Q_f = diag(terminal_weights). The thrust weight
    is given, as in the original, for the thrust normalised to hover, k_t u_t / g (the
    original's control is that ratio, with stationary value 1), so R(k_t) =
    diag(r_t (k_t / g)², r_ξ̇...): the weight follows k_t when the estimate moves.

    ``derivatives`` returns, for each stage, in the solver's scaled control ũ = S⁻¹ u with
    S = diag(g / k_t, 1, 1, 1) (the normalised thrust again, so that one regularisation μ suits
    every control):

    * ``AB`` (16 × 20): [[B S, A, 0], [0, 0, 1]], the Jacobian of (x⁺, 1) with respect to
      (ũ, x, 1) (column-major, so numpy reads each stage's block as its 20 × 16 transpose);
    * ``L`` (20 × 20): [[S ℓ_uu S + μ I, S ℓ_ux, S ℓ_u], [·, ℓ_xx, ℓ_x], [·, ·, 0]].
    """
    try:
        import casadi as ca  # type: ignore[import-untyped]
    except ImportError as exc:  # pragma: no cover - casadi is a declared dependency
        raise ImportError("the MPC needs casadi: pip install 'casadi>=3.6'") from exc

    for name, weights, size in (("state_weights", state_weights, N_STATE),
                                ("terminal_weights", terminal_weights, N_STATE),
                                ("control_weights", control_weights, N_CONTROL)):
        if len(weights) != size or not all(math.isfinite(w) and w >= 0 for w in weights):
            raise ValueError(f"{name} must be {size} non-negative numbers, got {weights!r}")
    if not all(w > 0 for w in control_weights):
        # R > 0 keeps every stage's control Hessian positive definite.
        raise ValueError(f"control_weights must be positive, got {control_weights!r}")
    if horizon_steps < 1:
        raise ValueError(f"horizon_steps must be at least 1, got {horizon_steps!r}")

    h = params.step_s
    g = params.gravity_m_s2
    n = horizon_steps
    kp = ca.DM(params.kp_rpy_per_s2)
    kd = ca.DM(params.kd_rpy_per_s)
    gravity = ca.DM([0.0, 0.0, -g])

    x = ca.SX.sym("x", N_STATE)
    u = ca.SX.sym("u", N_CONTROL)
    p = ca.SX.sym("p", N_PARAM)
    kt = p[PARAM_KT]

    def ode_expr(xs: Any, us: Any) -> Any:
        rpy, vel = xs[RPY], xs[VELOCITY]
        rpy_rate, rpy_cmd = xs[RPY_RATE], xs[RPY_COMMAND]
        cr, sr = ca.cos(rpy[0]), ca.sin(rpy[0])
        cp, sp = ca.cos(rpy[1]), ca.sin(rpy[1])
        cy, sy = ca.cos(rpy[2]), ca.sin(rpy[2])
        # Third column of R_z(ψ) R_y(θ) R_x(φ): the body z axis in the world frame.
        body_z = ca.vertcat(cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp)
        acc = kt * us[THRUST] * body_z + gravity + p[PARAM_A_EXT]
        rpy_acc = kp * (rpy_cmd - rpy) + kd * (us[RPY_COMMAND_RATE] - rpy_rate)
        return ca.vertcat(vel, rpy_rate, acc, rpy_acc, us[RPY_COMMAND_RATE])

    xdot = ode_expr(x, u)
    k1 = xdot
    k2 = ode_expr(x + (h / 2) * k1, u)
    k3 = ode_expr(x + (h / 2) * k2, u)
    k4 = ode_expr(x + h * k3, u)
    x_next = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)

    ode = ca.Function("quad_ode", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
    # Dense outputs throughout: the solver binds numpy arrays to CasADi's evaluation buffers,
    # which hold only the structural nonzeros of sparse outputs.
    step = ca.Function("quad_step", [x, u, p], [ca.densify(x_next)], ["x", "u", "p"],
                       ["x_next"])
    step_jacobians = ca.Function("quad_step_jacobians", [x, u, p],
                                 [ca.jacobian(x_next, x), ca.jacobian(x_next, u)],
                                 ["x", "u", "p"], ["A", "B"])

    x_ref = ca.SX.sym("x_ref", N_STATE)
    u_ref = ca.SX.sym("u_ref", N_CONTROL)
    q = ca.DM(list(state_weights))
    qf = ca.DM(list(terminal_weights))
    thrust_scale = g / kt  # S_tt: command units per normalised thrust
    r = ca.vertcat(control_weights[0] / (thrust_scale * thrust_scale),
                   ca.DM(list(control_weights[1:])))
    e = x - x_ref
    du = u - u_ref
    stage = (h / 2) * (ca.dot(e, q * e) + ca.dot(du, r * du))
    terminal = 0.5 * ca.dot(e, qf * e)
    stage_cost = ca.Function("stage_cost", [x, u, x_ref, u_ref, p], [stage],
                             ["x", "u", "x_ref", "u_ref", "p"], ["l"])
    terminal_cost = ca.Function("terminal_cost", [x, x_ref], [terminal],
                                ["x", "x_ref"], ["l_N"])

    # Derivatives in the scaled control ũ (see the docstring) for the Riccati recursion.
    mu = ca.SX.sym("mu")
    scale = ca.vertcat(thrust_scale, ca.DM.ones(N_CONTROL - 1))
    s_mat = ca.diag(ca.vertcat(scale, ca.DM.ones(N_STATE)))
    z = ca.vertcat(u, x)
    jac = ca.mtimes(ca.jacobian(x_next, z), s_mat)  # [B S, A]
    ab_aug = ca.vertcat(ca.horzcat(jac, ca.DM.zeros(N_STATE, 1)),
                        ca.horzcat(ca.DM.zeros(1, N_CONTROL + N_STATE), ca.DM.ones(1, 1)))
    grad = ca.mtimes(s_mat, ca.gradient(stage, z))
    hess = ca.mtimes(ca.mtimes(s_mat, ca.hessian(stage, z)[0]), s_mat)
    reg = ca.diag(ca.vertcat(mu * ca.DM.ones(N_CONTROL), ca.DM.zeros(N_STATE)))
    l_aug = ca.vertcat(ca.horzcat(hess + reg, grad), ca.horzcat(grad.T, ca.DM.zeros(1, 1)))
    stage_derivatives = ca.Function("stage_derivatives", [x, u, x_ref, u_ref, p, mu],
                                    [ca.densify(ab_aug), ca.densify(l_aug)])
    # p and mu (inputs 4, 5) are shared by every stage, not repeated.
    derivatives = stage_derivatives.map("derivatives", "serial", n, [4, 5], []).expand()

    grad_n = ca.gradient(terminal, x)
    hess_n = ca.hessian(terminal, x)[0]
    p_n = ca.vertcat(ca.horzcat(hess_n, grad_n), ca.horzcat(grad_n.T, ca.DM.zeros(1, 1)))
    terminal_derivatives = ca.Function("terminal_derivatives", [x, x_ref], [ca.densify(p_n)])

    xs = ca.SX.sym("X", N_STATE, n + 1)
    us = ca.SX.sym("U", N_CONTROL, n)
    xrs = ca.SX.sym("X_ref", N_STATE, n + 1)
    urs = ca.SX.sym("U_ref", N_CONTROL, n)
    stage_map = stage_cost.map("stage_costs", "serial", n, [4], [])
    total = (ca.sum2(stage_map(xs[:, :n], us, xrs[:, :n], urs, p))
             + terminal_cost(xs[:, n], xrs[:, n]))
    trajectory_cost = ca.Function("trajectory_cost", [xs, us, xrs, urs, p], [total],
                                  ["X", "U", "X_ref", "U_ref", "p"], ["J"])

    return ModelFunctions(ode=ode, step=step, step_jacobians=step_jacobians,
                          stage_cost=stage_cost, terminal_cost=terminal_cost,
                          derivatives=derivatives, terminal_derivatives=terminal_derivatives,
                          trajectory_cost=trajectory_cost, horizon_steps=n, params=params)
