"""Model predictive control by stagewise Newton / DDP (paper section III-B, eq. 7-9; aa §6.9).

Owns the MPC's settings (:class:`MPCConfig`), the trajectory optimiser (:class:`DDPSolver`),
the horizon reference built from the control layer's references (:func:`reference_horizon`)
and :class:`MPCController`, which implements the same
:class:`~missionlang.control.acceleration.Controller` protocol as the acceleration-based
controller: ``update(t, VehicleState, TrackingReference) -> RPYTCommand``.

The solver is the original's (GCOP ``Ddp`` in its default ``LQS`` mode): Gauss-Newton DDP, i.e.
iLQR. Each iteration linearises the RK4 dynamics along the current trajectory (no second
derivatives of the dynamics; the cost is quadratic, so its Hessian is exact), runs a Riccati
recursion backwards with the regularisation μ = 1e-3 on the control Hessian, and rolls the
nonlinear model forwards under the new affine feedback law with a backtracking line search
(step factor 0.25, GCOP's b1). Box limits on the controls are handled in the backward pass by
a small active-set box QP per stage (only at stages where the unconstrained step would leave
the box; the feedback rows of clamped controls are zeroed, as in Tassa, Mansard and Todorov,
ICRA 2014), and the forward pass clamps as well. It stops after ``max_iterations`` (10) or when
an iteration lowers the cost by less than ``min_cost_decrease`` (1e-2), the original's defaults
(aa §7.1). docs/mpc.md has the equations, the numbers and where they come from.

Division of work: CasADi (:mod:`missionlang.control.mpc_model`) evaluates the model, its
Jacobians and the cost derivatives, the derivatives for all 50 stages in one batched call; the
backward and forward passes are numpy. CasADi functions are called through their evaluation
buffers bound once to numpy arrays (``Function.buffer``), which costs ~0.3 µs a call instead of
~25 µs for a normal call with conversions.

Time is explicit: ``update(t, ...)`` shifts the previous solution by the whole steps elapsed
since the last call (warm start) and samples the reference at t + i h. Imports numpy, scipy's
LAPACK wrappers and missionlang.control (CasADi only through mpc_model, when a solver is
built); must not import the interpreter, the runner, the adapters, the estimators or the CLI.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.lapack import dposv  # type: ignore[import-untyped]

from missionlang.control.acceleration import (
    RPYTCommand,
    TrackingReference,
    VehicleState,
    body_rates_from_rpy_rates,
    rpy_rates_from_body_rates,
)
from missionlang.control.mpc_model import (
    N_CONTROL,
    N_PARAM,
    N_STATE,
    PARAM_A_EXT,
    PARAM_KT,
    POSITION,
    RPY,
    RPY_COMMAND,
    RPY_COMMAND_RATE,
    RPY_RATE,
    THRUST,
    VELOCITY,
    ModelFunctions,
    QuadModelParams,
    build_functions,
)
from missionlang.control.trajectory import ReferenceTrajectory

__all__ = [
    "DDPSolver",
    "FloatArray",
    "MPCConfig",
    "MPCController",
    "MPCReference",
    "MPCSolution",
    "body_rates_from_rpy_rates",
    "reference_from_samples",
    "reference_horizon",
    "rpy_rates_from_body_rates",
]

FloatArray = NDArray[np.float64]

# Augmented stage vector z = (ũ, x, 1): 4 controls, 15 states, the constant 1.
_NZ = N_CONTROL + N_STATE + 1
_NW = N_STATE + 1  # (x, 1)
_CONST = N_STATE  # index of the constant in (x, 1)


def _finite_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")


# Weights of the original's quad MPC, param/quad_mpc_controller_config.pbtxt of
# jhu-asco/aerial_autonomy (ddp_config Q, Qf, R), in the order p, rpy, v, rpy rates, rpy command.
_Q_DEFAULT = (100.0,) * 3 + (4.0,) * 3 + (100.0,) * 3 + (4.0,) * 3 + (0.0,) * 3
_QF_DEFAULT = (100.0,) * 3 + (800.0,) * 3 + (100.0,) * 3 + (100.0,) * 3 + (0.1,) * 3
_R_DEFAULT = (6.0, 4.0, 4.0, 4.0)


@dataclass(frozen=True)
class MPCConfig:
    """Settings of the MPC. Defaults are the original's (aa = ../shared/reference/
    aerial_autonomy.md); docs/mpc.md lists each with its source."""

    model: QuadModelParams = QuadModelParams()
    # aa §7.1 DDP defaults: N 50 (with h 0.02 s, a 1 s horizon).
    horizon_steps: int = 50
    # aa §7.1 DDP defaults: max_iters 10.
    max_iterations: int = 10
    # The first solve after a reset has no warm start; the original's connector runs that one
    # with 100 iterations when it initialises (aa §6.9).
    initial_max_iterations: int = 100
    # aa §7.1 DDP defaults: min_cost_decrease 1e-2 (in the cost's GCOP scaling, mpc_model).
    min_cost_decrease: float = 1e-2
    # aa §7.1 DDP defaults: mu 1e-3 (GCOP Ddp's mu0, the floor of its adaptive mu); added to
    # the control Hessian in the scaled controls (thrust normalised to hover).
    regularisation: float = 1e-3
    # GCOP Ddp's mumax 1e6: beyond it a stage's control Hessian is declared indefinite.
    max_regularisation: float = 1e6
    # GCOP Ddp's b1 0.25: the line-search step factor; 8 trials reach 0.25⁷ ≈ 6e-5.
    line_search_factor: float = 0.25
    line_search_trials: int = 8
    # Running state weights Q, terminal Qf, control R: the original's quad MPC
    # (param/quad_mpc_controller_config.pbtxt). R's thrust weight is for the thrust
    # normalised to hover, k_t u / g, as in the original (see mpc_model.build_functions).
    state_weights: tuple[float, ...] = _Q_DEFAULT
    terminal_weights: tuple[float, ...] = _QF_DEFAULT
    control_weights: tuple[float, ...] = _R_DEFAULT
    # aa §7.1 MPC connector defaults: min/max thrust command 40/80 (the autopilot's 0-100
    # command). The Matrice's quad-MPC bounds [0.7, 1.3] × hover (aa §7.2) are [42.9, 79.7]
    # at k_t = 0.16, the same range.
    min_thrust_normalised: float = 40.0
    max_thrust_normalised: float = 80.0
    # aa §7.2, Matrice quad MPC: rate bounds ±1 rad/s on the commanded roll/pitch/yaw rates.
    max_rpy_command_rate_rad_s: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # aa §7.1 quad MPC: default thrust gain 0.16 (m/s² per unit of command), used when the
    # state carries no estimate.
    thrust_gain_m_s2: float = 0.16
    # The original sends the control `look_ahead` steps ahead, growing to look_ahead_time
    # 0.2 s (aa §6.9), to cover the autopilot's delay on the real vehicle. On a model without
    # that delay it only degrades tracking, so the default is 0 (the first step).
    look_ahead_steps: int = 0

    def __post_init__(self) -> None:
        for name in ("horizon_steps", "max_iterations", "initial_max_iterations",
                     "line_search_trials"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)!r}")
        if not (math.isfinite(self.min_cost_decrease) and self.min_cost_decrease >= 0):
            raise ValueError(f"min_cost_decrease must be non-negative, got "
                             f"{self.min_cost_decrease!r}")
        _finite_positive("regularisation", self.regularisation)
        if not self.max_regularisation > self.regularisation:
            raise ValueError("max_regularisation must exceed regularisation")
        if not 0 < self.line_search_factor < 1:
            raise ValueError(f"line_search_factor must be in (0, 1), got "
                             f"{self.line_search_factor!r}")
        for name, size in (("state_weights", N_STATE), ("terminal_weights", N_STATE),
                           ("control_weights", N_CONTROL)):
            weights = getattr(self, name)
            if len(weights) != size or not all(math.isfinite(w) and w >= 0 for w in weights):
                raise ValueError(f"{name} must be {size} non-negative numbers, got {weights!r}")
        if not all(w > 0 for w in self.control_weights):
            raise ValueError(f"control_weights must be positive, got {self.control_weights!r}")
        if not (0 <= self.min_thrust_normalised < self.max_thrust_normalised
                and math.isfinite(self.max_thrust_normalised)):
            raise ValueError("the thrust range must satisfy 0 <= min < max, got "
                             f"[{self.min_thrust_normalised!r}, {self.max_thrust_normalised!r}]")
        if len(self.max_rpy_command_rate_rad_s) != 3 or not all(
                math.isfinite(r) and r > 0 for r in self.max_rpy_command_rate_rad_s):
            raise ValueError("max_rpy_command_rate_rad_s must be three positive numbers, got "
                             f"{self.max_rpy_command_rate_rad_s!r}")
        _finite_positive("thrust_gain_m_s2", self.thrust_gain_m_s2)
        if not 0 <= self.look_ahead_steps < self.horizon_steps:
            raise ValueError(f"look_ahead_steps must be in [0, horizon_steps), got "
                             f"{self.look_ahead_steps!r}")

    @property
    def step_s(self) -> float:
        """h, the model's step and the spacing of the horizon."""
        return self.model.step_s

    @property
    def control_lower(self) -> FloatArray:
        rates = self.max_rpy_command_rate_rad_s
        return np.array([self.min_thrust_normalised, -rates[0], -rates[1], -rates[2]])

    @property
    def control_upper(self) -> FloatArray:
        rates = self.max_rpy_command_rate_rad_s
        return np.array([self.max_thrust_normalised, rates[0], rates[1], rates[2]])


@dataclass(frozen=True)
class MPCReference:
    """The reference of one horizon: x̄_0..x̄_N (N+1 × 15) and ū_0..ū_{N-1} (N × 4)."""

    states: FloatArray
    controls: FloatArray


@dataclass(frozen=True)
class MPCSolution:
    """One solve: the optimised trajectory and how the solver got there.

    ``cost_history`` is the cost of the initial rollout followed by the cost after each
    accepted iteration (it never rises). ``converged`` is True when the solver stopped because
    an iteration lowered the cost by less than ``min_cost_decrease`` (or could not lower it),
    False when it ran out of iterations.
    """

    states: FloatArray
    controls: FloatArray
    cost: float
    iterations: int
    converged: bool
    cost_history: tuple[float, ...]


class DDPSolver:
    """Gauss-Newton DDP (iLQR) for eq. 9 on the 15 × 4 model with box-limited controls.

    ``solve(x0, reference, thrust_gain_m_s2, external_acc_m_s2, initial_controls)`` returns an
    :class:`MPCSolution`. The solver keeps preallocated work arrays bound to CasADi buffers,
    so one instance must not be used from two threads at once; the arrays it returns are
    copies.
    """

    def __init__(self, config: MPCConfig | None = None) -> None:
        self.config = config if config is not None else MPCConfig()
        c = self.config
        n = c.horizon_steps
        self.functions: ModelFunctions = build_functions(
            c.model, c.state_weights, c.terminal_weights, c.control_weights, n)
        self._n = n
        self._lower = c.control_lower
        self._upper = c.control_upper
        f = np.float64
        # Problem data.
        self._x0 = np.zeros(N_STATE, f)
        self._x_ref = np.zeros((n + 1, N_STATE), f)
        self._u_ref = np.zeros((n, N_CONTROL), f)
        self._p = np.zeros(N_PARAM, f)
        self._mu = np.zeros(1, f)
        # Nominal trajectory and the line search's candidate. Row-major (stages, n) arrays
        # are CasADi's column-per-stage matrices, so buffers bind them without copies.
        self._x = np.zeros((n + 1, N_STATE), f)
        self._u = np.zeros((n, N_CONTROL), f)
        self._xc = np.zeros((n + 1, N_STATE), f)
        self._uc = np.zeros((n, N_CONTROL), f)
        # Derivatives: per stage the augmented Jacobian, which numpy sees transposed (20 × 16,
        # CasADi's 16 × 20 block in column-major order), and the augmented cost (20 × 20).
        self._abt = np.zeros((n, _NZ, _NW), f)
        self._lz = np.zeros((n, _NZ, _NZ), f)
        self._p_n = np.zeros((_NW, _NW), f)
        self._cost = np.zeros(1, f)
        # Backward-pass work arrays and the gains: δu = G_k (δx, α). The fixed views save
        # ~1 µs of slicing per stage.
        self._vp = np.zeros((_NW, _NW), f)
        self._m = np.zeros((_NW, _NZ), f)
        self._h = np.zeros((_NZ, _NZ), f)
        nu = N_CONTROL
        self._h_uu = self._h[:nu, :nu]
        self._h_ux = self._h[:nu, nu:]
        self._h_xu = self._h[nu:, :nu]
        self._h_xx = self._h[nu:, nu:]
        self._h_u = self._h[:nu, nu + _CONST]
        self._schur = np.zeros((_NW, _NW), f)
        self._t = np.zeros((_NZ, _NW), f)
        self._t[nu:, :] = np.eye(_NW)
        self._t_gain = self._t[:nu]
        self._ht = np.zeros((_NZ, _NW), f)
        self._gains = np.zeros((n, nu, _NW), f)
        self._scale = np.ones(nu, f)
        self._abt_rows = [self._abt[k] for k in range(n)]
        self._ab_rows = [self._abt[k].T for k in range(n)]
        self._lz_rows = [self._lz[k] for k in range(n)]
        self._gain_rows = [self._gains[k] for k in range(n)]
        # Masks of the box QP, indexed by the bit set of clamped controls.
        self._qp_keep = []
        self._qp_eye = []
        self._qp_free_col = []
        self._qp_free = []
        for mask in range(1 << nu):
            free = np.array([0.0 if mask >> i & 1 else 1.0 for i in range(nu)])
            self._qp_keep.append(np.outer(free, free))
            self._qp_eye.append(np.diag(1.0 - free))
            self._qp_free_col.append(free[:, None].copy())
            self._qp_free.append(free)
        # Forward pass: two step buffers that feed each other (a → b, b → a), the control
        # input and the feedback vector (δx, α).
        self._fa = np.zeros(N_STATE, f)
        self._fb = np.zeros(N_STATE, f)
        self._fu = np.zeros(nu, f)
        self._w = np.zeros(_NW, f)
        self._du = np.zeros(nu, f)
        self._bind()

    # -- CasADi buffers -------------------------------------------------------------------
    def _bind(self) -> None:
        fn = self.functions
        self._keep: list[Any] = []  # buffers and memoryviews must outlive their use

        def bind(function: Any, args: Sequence[FloatArray],
                 results: Sequence[FloatArray]) -> Any:
            buf, trigger = function.buffer()
            for i, a in enumerate(args):
                assert a.flags.c_contiguous and a.size == function.nnz_in(i), function.name()
                mv = a.data  # a memoryview of the array's memory
                buf.set_arg(i, mv)
                self._keep.append(mv)
            for i, r in enumerate(results):
                assert r.flags.c_contiguous and r.size == function.nnz_out(i), function.name()
                mv = r.data
                buf.set_res(i, mv)
                self._keep.append(mv)
            self._keep.append(buf)
            return trigger

        n = self._n
        self._eval_derivatives = bind(
            fn.derivatives, [self._x[:n], self._u, self._x_ref[:n], self._u_ref, self._p,
                             self._mu], [self._abt, self._lz])
        self._eval_terminal = bind(fn.terminal_derivatives, [self._x[n], self._x_ref[n]],
                                   [self._p_n])
        self._eval_cost = bind(fn.trajectory_cost,
                               [self._xc, self._uc, self._x_ref, self._u_ref, self._p],
                               [self._cost])
        self._step_ab = bind(fn.step, [self._fa, self._fu, self._p], [self._fb])
        self._step_ba = bind(fn.step, [self._fb, self._fu, self._p], [self._fa])

    # -- public ---------------------------------------------------------------------------
    def solve(self, x0: ArrayLike, reference: MPCReference, thrust_gain_m_s2: float,
              external_acc_m_s2: ArrayLike = (0.0, 0.0, 0.0),
              initial_controls: ArrayLike | None = None,
              max_iterations: int | None = None) -> MPCSolution:
        """Minimise eq. 8 subject to eq. 7 from ``x0`` (15) for ``reference``.

        ``initial_controls`` (N × 4, clamped into the box) is the warm start; without it the
        reference controls are used. ``max_iterations`` overrides the config's for this call.
        """
        c = self.config
        n = self._n
        _finite_positive("thrust_gain_m_s2", thrust_gain_m_s2)
        x0_arr = np.asarray(x0, dtype=np.float64).reshape(N_STATE)
        if reference.states.shape != (n + 1, N_STATE) or reference.controls.shape != (
                n, N_CONTROL):
            raise ValueError(f"the reference must be ({n + 1}, {N_STATE}) states and "
                             f"({n}, {N_CONTROL}) controls, got {reference.states.shape} and "
                             f"{reference.controls.shape}")
        if not (np.isfinite(x0_arr).all() and np.isfinite(reference.states).all()
                and np.isfinite(reference.controls).all()):
            raise ValueError("the initial state and the reference must be finite")
        self._x0[:] = x0_arr
        self._x_ref[:] = reference.states
        self._u_ref[:] = reference.controls
        self._p[PARAM_KT] = thrust_gain_m_s2
        self._p[PARAM_A_EXT] = np.asarray(external_acc_m_s2, dtype=np.float64).reshape(3)
        # The scaled control ũ = u / s: the thrust normalised to hover (mpc_model).
        self._scale[THRUST] = c.model.gravity_m_s2 / thrust_gain_m_s2
        self._mu[0] = c.regularisation
        if initial_controls is None:
            self._uc[:] = self._u_ref
        else:
            self._uc[:] = np.asarray(initial_controls, dtype=np.float64).reshape(n, N_CONTROL)
        np.clip(self._uc, self._lower, self._upper, out=self._uc)

        cost = self._rollout(None)
        self._x[:] = self._xc
        self._u[:] = self._uc
        history = [cost]
        limit = c.max_iterations if max_iterations is None else max_iterations
        iterations = 0
        converged = False
        while iterations < limit:
            iterations += 1
            self._eval_derivatives()
            self._eval_terminal()
            if not self._backward():
                break  # the regularisation hit its maximum: keep the current trajectory
            new_cost = self._line_search(cost)
            if new_cost is None:
                converged = True  # no step lowers the cost: a local minimum as far as it can tell
                break
            decrease = cost - new_cost
            cost = new_cost
            history.append(cost)
            self._x[:] = self._xc
            self._u[:] = self._uc
            if decrease < c.min_cost_decrease:
                converged = True
                break
        return MPCSolution(states=self._x.copy(), controls=self._u.copy(), cost=cost,
                           iterations=iterations, converged=converged,
                           cost_history=tuple(history))

    def cost(self, states: ArrayLike, controls: ArrayLike, reference: MPCReference,
             thrust_gain_m_s2: float) -> float:
        """Eq. 8 for a given trajectory (the function the solver minimises)."""
        j = self.functions.trajectory_cost(np.asarray(states).T, np.asarray(controls).T,
                                           reference.states.T, reference.controls.T,
                                           [thrust_gain_m_s2, 0.0, 0.0, 0.0])
        return float(j)

    # -- passes ---------------------------------------------------------------------------
    def _backward(self) -> bool:
        """Riccati recursion on V(δx) = ½ (δx, 1)ᵀ P (δx, 1); fills the gains. False if a
        control Hessian stays indefinite up to the maximum regularisation."""
        c = self.config
        while True:
            if self._backward_once():
                break
            # Indefinite: raise μ (GCOP's response) and redo the pass with new derivatives.
            self._mu[0] *= 10.0
            if self._mu[0] > c.max_regularisation:
                return False
            self._eval_derivatives()
        # The gains in the scaled controls, to the physical ones: δu = s ∘ δũ.
        self._gains *= self._scale[None, :, None]
        return True

    def _backward_once(self) -> bool:
        n = self._n
        vp, m, h, schur = self._vp, self._m, self._h, self._schur
        h_uu, h_ux, h_xu, h_xx = self._h_uu, self._h_ux, self._h_xu, self._h_xx
        abt_rows, ab_rows, lz_rows, gain_rows = (self._abt_rows, self._ab_rows, self._lz_rows,
                                                 self._gain_rows)
        # Bounds on the scaled step δũ: lower - u <= s ∘ δũ <= upper - u, as Python floats
        # (comparing four floats is ~5x cheaper than numpy comparisons and any()).
        lo_all = ((self._lower - self._u) / self._scale).tolist()
        hi_all = ((self._upper - self._u) / self._scale).tolist()
        vp[:] = self._p_n
        dot, add, subtract, negative = np.dot, np.add, np.subtract, np.negative
        for k in range(n - 1, -1, -1):
            dot(vp, ab_rows[k], out=m)
            dot(abt_rows[k], m, out=h)
            add(h, lz_rows[k], out=h)
            _, sol, info = dposv(h_uu, h_ux)
            if info != 0:
                return False
            # sol = H_uu⁻¹ (H_ux, h_u), so the unconstrained step is δũ = -sol[:, const].
            s0, s1, s2, s3 = sol[:, _CONST].tolist()
            lo, hi = lo_all[k], hi_all[k]
            if (-s0 < lo[0] or -s0 > hi[0] or -s1 < lo[1] or -s1 > hi[1]
                    or -s2 < lo[2] or -s2 > hi[2] or -s3 < lo[3] or -s3 > hi[3]):
                if not self._box_qp(k, [-s0, -s1, -s2, -s3], lo, hi):
                    return False
            else:
                negative(sol, out=gain_rows[k])
                dot(h_xu, sol, out=schur)
                subtract(h_xx, schur, out=vp)
        return True

    def _box_qp(self, k: int, step: list[float], lo: list[float], hi: list[float]) -> bool:
        """Stage k's step with the controls kept in the box, and the value update for it.

        A primal-dual active-set solve of min ½ δũᵀ H_uu δũ + h_uᵀ δũ, lo <= δũ <= hi,
        starting from the clamp of the unconstrained ``step``: clamped rows and columns of
        H_uu become identity rows, the clamped values move to the right-hand side, and a
        control is released when its gradient points into the box. Clamped controls get no
        feedback. The value function then follows from δũ = K δx + k exactly:
        P = Tᵀ H T with T = [[K, k], [I, 0], [0, 1]].
        """
        nu = N_CONTROL
        h_uu, h_ux, h_u = self._h_uu, self._h_ux, self._h_u
        mask = 0  # bit i: control i clamped
        low = 0  # bit i: ... at its lower bound
        fixed = [0.0] * nu
        for i in range(nu):
            if step[i] < lo[i]:
                mask |= 1 << i
                low |= 1 << i
                fixed[i] = lo[i]
            elif step[i] > hi[i]:
                mask |= 1 << i
                fixed[i] = hi[i]
        tol = 1e-12
        for _ in range(2 * nu + 1):
            fixed_arr = np.array(fixed)
            hm = h_uu * self._qp_keep[mask]
            hm += self._qp_eye[mask]
            rhs = h_ux * self._qp_free_col[mask]
            rhs[:, _CONST] += self._qp_free[mask] * np.dot(h_uu, fixed_arr) - fixed_arr
            _, sol, info = dposv(hm, rhs)
            if info != 0:
                return False
            step_arr = -sol[:, _CONST]
            step = step_arr.tolist()
            grad = (h_u + np.dot(h_uu, step_arr)).tolist()
            changed = False
            for i in range(nu):
                bit = 1 << i
                if mask & bit:
                    if (grad[i] < 0.0) if low & bit else (grad[i] > 0.0):
                        mask &= ~bit
                        low &= ~bit
                        fixed[i] = 0.0
                        changed = True
                elif step[i] < lo[i] - tol:
                    mask |= bit
                    low |= bit
                    fixed[i] = lo[i]
                    changed = True
                elif step[i] > hi[i] + tol:
                    mask |= bit
                    fixed[i] = hi[i]
                    changed = True
            if not changed:
                break
        gain = self._t_gain
        np.negative(sol, out=gain)
        self._gain_rows[k][:] = gain
        np.dot(self._h, self._t, out=self._ht)
        np.dot(self._t.T, self._ht, out=self._vp)
        return True

    def _line_search(self, cost: float) -> float | None:
        """Forward passes at α = 1, b1, b1², ...: the first with a lower cost is kept in the
        candidate arrays. None if no trial lowers the cost."""
        c = self.config
        alpha = 1.0
        for _ in range(c.line_search_trials):
            new_cost = self._rollout(alpha)
            if new_cost < cost:
                return new_cost
            alpha *= c.line_search_factor
        return None

    def _rollout(self, alpha: float | None) -> float:
        """Roll the model forward into the candidate arrays. With ``alpha`` None the candidate
        controls are applied as they are (already in the box); otherwise
        u_k = clamp(ū_k + G_k (x_k − x̄_k, α)), G_k from the backward pass."""
        n = self._n
        xc, uc, x, u = self._xc, self._uc, self._x, self._u
        lower, upper = self._lower, self._upper
        # Two buffers feeding each other: the state never needs copying into the input.
        cur, nxt = self._fa, self._fb
        step, other = self._step_ab, self._step_ba
        fu = self._fu
        cur[:] = self._x0
        xc[0] = cur
        if alpha is None:
            for k in range(n):
                fu[:] = uc[k]
                step()
                xc[k + 1] = nxt
                cur, nxt, step, other = nxt, cur, other, step
        else:
            w, du, gains = self._w, self._du, self._gain_rows
            w_x = w[:N_STATE]
            w[_CONST] = alpha
            dot, subtract, add = np.dot, np.subtract, np.add
            minimum, maximum = np.minimum, np.maximum
            for k in range(n):
                subtract(cur, x[k], out=w_x)
                dot(gains[k], w, out=du)
                add(u[k], du, out=fu)
                minimum(fu, upper, out=fu)
                maximum(fu, lower, out=fu)
                uc[k] = fu
                step()
                xc[k + 1] = nxt
                cur, nxt, step, other = nxt, cur, other, step
        self._eval_cost()
        return float(self._cost[0])


# -- references -------------------------------------------------------------------------
def reference_from_samples(positions_m: ArrayLike, velocities_m_s: ArrayLike,
                           accelerations_m_s2: ArrayLike, yaws_rad: ArrayLike,
                           yaw_rates_rad_s: ArrayLike, thrust_gain_m_s2: float,
                           gravity_m_s2: float = 9.81) -> MPCReference:
    """The horizon reference from N+1 samples of a position/yaw reference.

    x̄ takes position, velocity and yaw from the samples, roll and pitch from the thrust
    direction a − g (the paper's eq. 3-5, vectorised, for each sample's own yaw), zero roll
    and pitch rates with the yaw rate from the samples, and the commanded angles equal to the
    reference angles. ū_i = (‖a_i − g‖ / k_t, 0, 0, ψ̇_i): the thrust command that produces the
    reference acceleration (eq. 10); at rest it is the hover command g / k_t, the original's
    stationary control (aa §6.9: (1, 0, 0, 0) in its normalised thrust).
    """
    p = np.asarray(positions_m, dtype=np.float64)
    v = np.asarray(velocities_m_s, dtype=np.float64)
    a = np.asarray(accelerations_m_s2, dtype=np.float64)
    yaw = np.asarray(yaws_rad, dtype=np.float64).reshape(-1)
    yaw_rate = np.asarray(yaw_rates_rad_s, dtype=np.float64).reshape(-1)
    n1 = yaw.shape[0]
    if p.shape != (n1, 3) or v.shape != (n1, 3) or a.shape != (n1, 3) or yaw_rate.shape != (
            n1,) or n1 < 2:
        raise ValueError("reference samples must be N+1 >= 2 rows: positions, velocities and "
                         "accelerations (N+1, 3), yaws and yaw rates (N+1,)")
    _finite_positive("thrust_gain_m_s2", thrust_gain_m_s2)
    thrust_vec = a.copy()
    thrust_vec[:, 2] += gravity_m_s2
    # A reference that asks to fall faster than gravity has no upright attitude; floor the
    # vertical part as the acceleration controller does.
    thrust_vec[:, 2] = np.maximum(thrust_vec[:, 2], 1e-6)
    thrust = np.linalg.norm(thrust_vec, axis=1)
    sy, cy = np.sin(yaw), np.cos(yaw)
    nx, ny, nz = (thrust_vec / thrust[:, None]).T
    roll = np.arcsin(np.clip(nx * sy - ny * cy, -1.0, 1.0))
    pitch = np.arctan2(nx * cy + ny * sy, nz)
    states = np.zeros((n1, N_STATE))
    states[:, POSITION] = p
    states[:, RPY] = np.column_stack((roll, pitch, yaw))
    states[:, VELOCITY] = v
    states[:, RPY_RATE.start + 2] = yaw_rate
    states[:, RPY_COMMAND] = states[:, RPY]
    controls = np.zeros((n1 - 1, N_CONTROL))
    controls[:, THRUST] = thrust[:-1] / thrust_gain_m_s2
    controls[:, RPY_COMMAND_RATE.start + 2] = yaw_rate[:-1]
    return MPCReference(states=states, controls=controls)


def reference_horizon(t: float, reference: TrackingReference, horizon_steps: int,
                      step_s: float, thrust_gain_m_s2: float,
                      trajectory: ReferenceTrajectory | None = None,
                      trajectory_start_s: float = 0.0, yaw_origin_rad: float | None = None,
                      gravity_m_s2: float = 9.81) -> MPCReference:
    """The reference over the horizon t, t + h, ..., t + N h.

    With a ``trajectory`` (any ReferenceTrajectory, e.g. rest_to_rest or poke), position,
    velocity and acceleration are sampled from it at (t − trajectory_start_s) + i h: the exact
    preview the MPC is for. Without one, the single-instant ``reference`` is extrapolated with
    its own velocity and acceleration (p + v τ + ½ a τ², v + a τ, a), which is exact for a
    waypoint (v = a = 0) and for a constant-acceleration segment. Yaw follows ψ_r + ψ̇_r τ in
    both cases, unwrapped to lie within π of ``yaw_origin_rad`` (the vehicle's yaw) so that the
    cost never sees a 2π jump.
    """
    n1 = horizon_steps + 1
    tau = np.arange(n1) * step_s
    if trajectory is not None:
        samples = [trajectory.sample(t - trajectory_start_s + float(ti)) for ti in tau]
        p = np.array([s[0] for s in samples], dtype=np.float64)[:, :3]
        v = np.array([s[1] for s in samples], dtype=np.float64)[:, :3]
        a = np.array([s[2] for s in samples], dtype=np.float64)[:, :3]
    else:
        p0 = np.asarray(reference.position_m, dtype=np.float64)
        v0 = np.asarray(reference.velocity_m_s, dtype=np.float64)
        a0 = np.asarray(reference.acceleration_m_s2, dtype=np.float64)
        tt = tau[:, None]
        p = p0 + v0 * tt + 0.5 * a0 * tt * tt
        v = v0 + a0 * tt
        a = np.broadcast_to(a0, (n1, 3))
    yaw0 = reference.yaw_rad
    if yaw_origin_rad is not None:
        yaw0 = yaw_origin_rad + math.remainder(yaw0 - yaw_origin_rad, 2.0 * math.pi)
    yaw = yaw0 + reference.yaw_rate_rad_s * tau
    yaw_rate = np.full(n1, reference.yaw_rate_rad_s)
    return reference_from_samples(p, v, a, yaw, yaw_rate, thrust_gain_m_s2, gravity_m_s2)


# -- attitude kinematics: rpy_rates_from_body_rates and body_rates_from_rpy_rates live in
# control/acceleration.py (pure Python: the flight behaviors use them without this module)


# -- controller -------------------------------------------------------------------------
class MPCController:
    """The MPC behind the :class:`~missionlang.control.acceleration.Controller` protocol:
    ``update(t, state, reference) -> RPYTCommand``, usable wherever AccelerationController is.

    Per call:

    1. The model state x_0: position, velocity, roll/pitch/yaw from ``state``; the Euler-angle
       rates from its body angular velocity; the commanded angles from what this controller
       sent last (roll, pitch) and its yaw-rate commands integrated over the elapsed time, as
       the original's connector keeps them (aa §6.9). k_t is ``state.thrust_gain_m_s2`` when
       set, else the config's.
    2. The horizon reference (:func:`reference_horizon`): from the trajectory given to
       :meth:`set_trajectory` if any, else extrapolated from ``reference``.
    3. Warm start: the previous controls shifted by the whole steps elapsed since the previous
       call (the last control repeated at the end). The first call after a reset starts from
       the reference controls (hover) and may use ``initial_max_iterations`` (100), as the
       original's connector does when it initialises (aa §6.9).
    4. :class:`DDPSolver`, then the command: roll and pitch are the commanded angles the model
       predicts ``look_ahead_steps`` + 1 steps ahead (the end of the current step with the
       default 0), the yaw rate and the thrust (already within [min, max]) are that step's
       controls, as the original outputs them (aa §6.9).

    The controller keeps the warm start between calls; :meth:`reset` forgets it.
    """

    def __init__(self, config: MPCConfig | None = None) -> None:
        self.config = config if config is not None else MPCConfig()
        self.solver = DDPSolver(self.config)
        self._trajectory: ReferenceTrajectory | None = None
        self._trajectory_start_s = 0.0
        self.last_solution: MPCSolution | None = None
        self.last_reference: MPCReference | None = None
        # The external acceleration a_ext (m/s², world frame) the model predicts with, e.g.
        # a contact-force estimate (eq. 15) rotated to the world frame; zero by default.
        self.external_acc_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start and the commanded-angle memory."""
        self._last_t: float | None = None
        self._rpy_command: list[float] | None = None
        self._last_yaw_rate = 0.0
        self.last_solution = None

    def set_trajectory(self, trajectory: ReferenceTrajectory | None,
                       start_time_s: float = 0.0) -> None:
        """Preview ``trajectory`` (time 0 of it at ``start_time_s``) instead of extrapolating
        the per-call reference; None goes back to extrapolation."""
        self._trajectory = trajectory
        self._trajectory_start_s = float(start_time_s)

    def update(self, t: float, state: VehicleState,
               reference: TrackingReference) -> RPYTCommand:
        """The command for time ``t`` (s)."""
        c = self.config
        n = c.horizon_steps
        h = c.step_s
        kt = state.thrust_gain_m_s2 if state.thrust_gain_m_s2 is not None \
            else c.thrust_gain_m_s2
        _finite_positive("thrust_gain_m_s2", kt)
        roll, pitch = state.roll_rad, state.pitch_rad
        elapsed = 0.0 if self._last_t is None else t - self._last_t
        if elapsed < 0.0:
            raise ValueError(f"time went backwards: {t!r} after {self._last_t!r}")
        if self._rpy_command is None:
            self._rpy_command = [roll, pitch, state.yaw_rad]
        else:
            self._rpy_command[2] += self._last_yaw_rate * elapsed
        yaw_cmd = self._rpy_command[2]
        # The measured yaw is wrapped; the model's is continuous: take the branch nearest the
        # commanded yaw so their difference (the model's K_p term) is never off by 2π.
        yaw = yaw_cmd + math.remainder(state.yaw_rad - yaw_cmd, 2.0 * math.pi)
        x0 = np.empty(N_STATE)
        x0[POSITION] = state.position_m
        x0[RPY] = (roll, pitch, yaw)
        x0[VELOCITY] = state.velocity_m_s
        x0[RPY_RATE] = rpy_rates_from_body_rates(roll, pitch, state.angular_velocity_rad_s)
        x0[RPY_COMMAND] = self._rpy_command

        ref = reference_horizon(t, reference, n, h, kt, self._trajectory,
                                self._trajectory_start_s, yaw_origin_rad=yaw,
                                gravity_m_s2=c.model.gravity_m_s2)
        previous = self.last_solution
        warm: FloatArray | None = None
        if previous is not None:
            shift = min(n, max(0, int(round(elapsed / h))))
            warm = np.empty((n, N_CONTROL))
            warm[:n - shift] = previous.controls[shift:]
            warm[n - shift:] = previous.controls[-1]
        solution = self.solver.solve(
            x0, ref, kt, self.external_acc_m_s2, warm,
            max_iterations=c.initial_max_iterations if previous is None else None)
        self.last_solution = solution
        self.last_reference = ref
        self._last_t = t

        la = c.look_ahead_steps
        command_rpy = solution.states[la + 1, RPY_COMMAND]
        control = solution.controls[la]
        self._rpy_command = [float(command_rpy[0]), float(command_rpy[1]), yaw_cmd]
        self._last_yaw_rate = float(control[RPY_COMMAND_RATE.start + 2])
        thrust = float(control[THRUST])
        return RPYTCommand(roll_rad=float(command_rpy[0]), pitch_rad=float(command_rpy[1]),
                           yaw_rate_rad_s=self._last_yaw_rate, thrust_normalised=thrust,
                           thrust_m_s2=kt * thrust)
