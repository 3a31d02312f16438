"""Rest-to-rest degree-9 reference trajectories (paper section III-C 1, aa §6.6).

Owns :func:`rest_to_rest` (the per-axis degree-9 polynomial from a start to a goal that starts
and ends at rest, with derivatives 1-4 zero at both ends), its sampled derivatives up to snap,
the duration rule :func:`duration_for` (T = max(distance / average speed, minimum duration), as
in the original), the :class:`ReferenceTrajectory` protocol that the poke trajectory also
satisfies, and :func:`jerk_and_snap` (any reference's third and fourth derivatives, exact or by
central differences, for the controller's feed-forward through the attitude's lag).

The original solves a 10×10 linear system per axis (by QR) for every new reference. Its
solution is always the same normalised profile, so this module uses the closed form

    p(t) = p0 + (p1 − p0) s(t / T),    s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹,

whose derivatives factor through q = τ(1 − τ):

    s'  = 630 q⁴                   s''  = 2520 q³ (1 − 2τ)
    s''' = 2520 q² (3 − 14 q)      s'''' = 15120 q (1 − 7 q)(1 − 2τ)

(each is the τ-derivative of the one before, using dq/dτ = 1 − 2τ). q is zero at τ = 0 and
τ = 1 and every derivative carries a factor of it, so derivatives 1-4 are zero at both ends;
s(0) = 0 and s(1) = 126 − 420 + 540 − 315 + 70 = 1. Building a reference is a subtraction,
sampling a few multiplications: no linear solve anywhere. tests/test_trajectory.py checks the
factored forms against the polynomial's coefficients, against a 10×10 boundary-value solve and
against finite differences.

Imports numpy and :mod:`missionlang.control.config`; must not import the controllers, the
estimators, the interpreter, the runner, the adapters or the CLI.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from missionlang.control.config import TrajectoryConfig

__all__ = [
    "DIFFERENCE_STEP_S",
    "FloatArray",
    "PEAK_SPEED_RATIO",
    "ReferenceTrajectory",
    "RestToRest",
    "Sample",
    "duration_for",
    "jerk_and_snap",
    "profile",
    "rest_to_rest",
]

FloatArray = NDArray[np.float64]
Sample = tuple[FloatArray, FloatArray, FloatArray]
"""(position, velocity, acceleration) at one instant, each a 1-D float array."""

PEAK_SPEED_RATIO = 630.0 / 256.0
"""Peak speed over average speed of the profile: s'(1/2) = 630 / 2⁸ ≈ 2.461 (aa §6.6: "peak
speed ≈ 2.46 × max_velocity")."""

_DEFAULTS = TrajectoryConfig()


@runtime_checkable
class ReferenceTrajectory(Protocol):
    """A reference the controller can track: ``sample(t)`` for any t, ``duration_s`` long
    (``math.inf`` for one that never ends, like the poke)."""

    @property
    def duration_s(self) -> float:
        """Length in seconds; samples after it stay at the last value."""
        ...

    def sample(self, t: float) -> Sample:
        """(position, velocity, acceleration) at time ``t`` (s)."""
        ...


def profile(tau: float, order: int = 0) -> float:
    """The normalised rest-to-rest profile s(τ) or its ``order``-th derivative in τ (0-4),
    for τ in [0, 1] (outside it: s held at 0 or 1, derivatives 0)."""
    if order not in (0, 1, 2, 3, 4):
        raise ValueError(f"order must be 0 to 4, got {order!r}")
    if tau <= 0.0:
        return 0.0
    if tau >= 1.0:
        return 1.0 if order == 0 else 0.0
    q = tau - tau * tau
    if order == 0:
        return tau ** 5 * (126.0 + tau * (-420.0 + tau * (540.0 + tau * (-315.0 + 70.0 * tau))))
    if order == 1:
        return 630.0 * q * q * q * q
    if order == 2:
        return 2520.0 * q * q * q * (1.0 - 2.0 * tau)
    if order == 3:
        return 2520.0 * q * q * (3.0 - 14.0 * q)
    return 15120.0 * q * (1.0 - 7.0 * q) * (1.0 - 2.0 * tau)


def duration_for(distance_m: float,
                 average_speed_m_s: float = _DEFAULTS.average_speed_m_s,
                 min_duration_s: float = _DEFAULTS.min_duration_s) -> float:
    """Duration of a rest-to-rest reference: T = max(distance / speed, min duration), the
    original's rule (aa §6.6, T = max(‖e_xyz‖ / max_velocity, min_tf)).

    The defaults are the original's deployed pick-place polynomial {max_vel 0.3, min_tf 4}
    (aa §7.2; :class:`~missionlang.control.config.TrajectoryConfig`). The speed is the
    *average* speed; the peak is :data:`PEAK_SPEED_RATIO` times it. As in the original, the
    speed must be below 2 m/s and the minimum duration above 0.01 s (``ValueError``).
    """
    TrajectoryConfig(average_speed_m_s, min_duration_s)  # validates, with the config's messages
    if not (math.isfinite(distance_m) and distance_m >= 0.0):
        raise ValueError(f"distance_m must be non-negative and finite, got {distance_m!r}")
    return max(distance_m / average_speed_m_s, min_duration_s)


def _as_vector(name: str, values: ArrayLike) -> tuple[FloatArray, list[float]]:
    vec = np.array(values, dtype=np.float64)
    if vec.ndim != 1 or vec.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D vector, got shape {vec.shape}")
    as_list: list[float] = vec.tolist()
    # math on the list: a few axes check ~7x faster than np.isfinite(...).all()
    if not all(map(math.isfinite, as_list)):
        raise ValueError(f"{name} must be finite, got {as_list}")
    return vec, as_list


class RestToRest:
    """A degree-9 rest-to-rest reference from ``start`` to ``goal`` in ``duration_s``.

    Any number of axes (x, y, z; add yaw as a fourth, unwrapped so that goal − start is the
    turn you want). Sampling clamps t to [0, duration_s]: before the start the reference holds
    the start, after the end the goal, with zero derivatives. Returned arrays are new each call.
    """

    __slots__ = ("_start", "_goal", "_delta", "_start_list", "_delta_list", "_three",
                 "_duration_s", "_inv_t", "_zeros")

    def __init__(self, start: ArrayLike, goal: ArrayLike, duration_s: float) -> None:
        self._start, self._start_list = _as_vector("start", start)
        self._goal, goal_list = _as_vector("goal", goal)
        if len(goal_list) != len(self._start_list):
            raise ValueError(f"start and goal must have the same length, got "
                             f"{len(self._start_list)} and {len(goal_list)}")
        duration_s = float(duration_s)
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
        self._delta = self._goal - self._start
        # Python floats for sampling: for a handful of axes, float arithmetic and one np.array
        # per output is as fast as numpy expressions (each ~0.4 µs of call overhead).
        self._delta_list: list[float] = [
            g - p for g, p in zip(goal_list, self._start_list, strict=True)]
        # x, y, z is the common case: unrolled, it samples in half the time of the loops.
        self._three: tuple[float, float, float, float, float, float] | None = None
        if len(goal_list) == 3:
            (x, y, z), (dx, dy, dz) = self._start_list, self._delta_list
            self._three = (x, y, z, dx, dy, dz)
        self._duration_s = duration_s
        self._inv_t = 1.0 / duration_s
        self._zeros = np.zeros_like(self._start)

    @property
    def start(self) -> FloatArray:
        return self._start.copy()

    @property
    def goal(self) -> FloatArray:
        return self._goal.copy()

    @property
    def duration_s(self) -> float:
        return self._duration_s

    def __repr__(self) -> str:
        return (f"RestToRest(start={self._start.tolist()}, goal={self._goal.tolist()}, "
                f"duration_s={self._duration_s!r})")

    def _tau(self, t: float) -> float:
        tau = t * self._inv_t
        if tau != tau:
            raise ValueError("t must be a number, got nan")
        return tau

    def sample(self, t: float) -> Sample:
        """(position, velocity, acceleration) at time ``t`` (s), t clamped to [0, T]."""
        tau = self._tau(t)
        if tau <= 0.0:
            return self._start.copy(), self._zeros.copy(), self._zeros.copy()
        if tau >= 1.0:
            return self._goal.copy(), self._zeros.copy(), self._zeros.copy()
        inv_t = self._inv_t
        q = tau - tau * tau
        q3 = q * q * q
        s0 = tau ** 5 * (126.0 + tau * (-420.0 + tau * (540.0 + tau * (-315.0 + 70.0 * tau))))
        s1 = 630.0 * q3 * q * inv_t
        s2 = 2520.0 * q3 * (1.0 - 2.0 * tau) * inv_t * inv_t
        three = self._three
        if three is not None:
            x, y, z, dx, dy, dz = three
            return (np.array((x + dx * s0, y + dy * s0, z + dz * s0)),
                    np.array((dx * s1, dy * s1, dz * s1)),
                    np.array((dx * s2, dy * s2, dz * s2)))
        d = self._delta_list
        return (np.array([p + e * s0 for p, e in zip(self._start_list, d, strict=True)]),
                np.array([e * s1 for e in d]),
                np.array([e * s2 for e in d]))

    def derivative(self, t: float, order: int) -> FloatArray:
        """The ``order``-th time derivative (0 position ... 4 snap) at ``t``, t clamped."""
        tau = self._tau(t)
        s = profile(tau, order)
        if order == 0:
            return self._start + self._delta * s
        return self._delta * (s * self._inv_t ** order)

    def jerk(self, t: float) -> FloatArray:
        """Third derivative (m/s³ for a position axis) at ``t``, t clamped."""
        return self.derivative(t, 3)

    def snap(self, t: float) -> FloatArray:
        """Fourth derivative (m/s⁴ for a position axis) at ``t``, t clamped."""
        return self.derivative(t, 4)


#: The step of the central differences :func:`jerk_and_snap` falls back on (s, mine): a tick
#: of a 50 Hz mission. On the degree-9 profile over 2 s (the shortest reference the missions
#: fly) they are within 0.3 % of the peak jerk and 4 % of the peak snap of the exact ones
#: (the most at the very ends, where the snap rises steeply from 0).
DIFFERENCE_STEP_S = 0.02


def jerk_and_snap(trajectory: ReferenceTrajectory, t: float,
                  step_s: float = DIFFERENCE_STEP_S) -> tuple[FloatArray, FloatArray]:
    """The jerk and snap (third and fourth derivatives) of ``trajectory`` at ``t``: exact from
    its ``derivative(t, order)`` when it has one (:class:`RestToRest`, the poke), else central
    differences of its sampled acceleration ``step_s`` either side (a reference that only
    samples p, v, a)."""
    derivative = getattr(trajectory, "derivative", None)
    if derivative is not None:
        return derivative(t, 3), derivative(t, 4)
    before = trajectory.sample(t - step_s)[2]
    now = trajectory.sample(t)[2]
    after = trajectory.sample(t + step_s)[2]
    return ((after - before) / (2.0 * step_s),
            (after - 2.0 * now + before) / (step_s * step_s))


def rest_to_rest(start: ArrayLike, goal: ArrayLike, duration_s: float) -> RestToRest:
    """The degree-9 rest-to-rest reference from ``start`` to ``goal`` over ``duration_s``
    (paper section III-C 1). Use :func:`duration_for` for the original's duration rule."""
    return RestToRest(start, goal, duration_s)
