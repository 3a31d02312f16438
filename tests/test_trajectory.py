"""The degree-9 rest-to-rest reference (paper section III-C 1, aa §6.6): the closed form against
the polynomial's coefficients, a 10×10 boundary-value solve and finite differences; boundary
conditions, clamping of t, the duration rule, and jerk_and_snap (exact, or by differences)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from missionlang.control.config import TrajectoryConfig
from missionlang.control.trajectory import (
    DIFFERENCE_STEP_S,
    PEAK_SPEED_RATIO,
    ReferenceTrajectory,
    RestToRest,
    duration_for,
    jerk_and_snap,
    profile,
    rest_to_rest,
)

# s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹, written out independently of the module.
S = Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
TAUS = np.linspace(0.0, 1.0, 201)


def _random_references(n: int, seed: int) -> list[RestToRest]:
    rng = np.random.default_rng(seed)
    return [rest_to_rest(rng.uniform(-5, 5, 3), rng.uniform(-5, 5, 3), rng.uniform(2.0, 10.0))
            for _ in range(n)]


def _value(ref: RestToRest, t: float, order: int) -> np.ndarray:
    """Derivative ``order`` through the public API: sample() for 0-2, jerk()/snap() for 3-4."""
    if order <= 2:
        return ref.sample(t)[order]
    return ref.jerk(t) if order == 3 else ref.snap(t)


# ---- the normalised profile ----------------------------------------------------------------------

@pytest.mark.parametrize("order", range(5))
def test_factored_derivatives_equal_the_polynomials_derivatives(order: int) -> None:
    expected = S.deriv(order)(TAUS) if order else S(TAUS)
    got = np.array([profile(float(tau), order) for tau in TAUS])
    assert np.allclose(got, expected, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(expected))))


def test_boundary_conditions_of_the_polynomial() -> None:
    # Exact, on the integer coefficients: s(0) = 0, s(1) = 1, derivatives 1-4 zero at both ends.
    assert S(0.0) == 0.0 and S(1.0) == 1.0
    for k in range(1, 5):
        assert S.deriv(k)(0.0) == 0.0
        assert S.deriv(k)(1.0) == 0.0
    assert S.deriv(5)(0.0) != 0.0  # the fifth does not: the profile starts like τ⁵
    # The module's factored forms approach the same values at the ends (snap ~ 15120 τ).
    for k in range(1, 5):
        assert abs(profile(1e-12, k)) < 1e-7 and abs(profile(1.0 - 1e-12, k)) < 1e-7
    assert profile(0.5, 0) == pytest.approx(0.5, abs=1e-15)  # symmetric about the midpoint


def test_peak_speed_is_2_46_times_the_average() -> None:
    assert profile(0.5, 1) == pytest.approx(PEAK_SPEED_RATIO, rel=1e-15)
    assert np.max(S.deriv(1)(TAUS)) == pytest.approx(PEAK_SPEED_RATIO, rel=1e-12)
    assert PEAK_SPEED_RATIO == pytest.approx(2.4609375)


# ---- the reference -------------------------------------------------------------------------------

def _boundary_solve_coefficients(delta: np.ndarray, duration_s: float) -> np.ndarray:
    """The original's method: 10 boundary conditions (position and derivatives 1-4 at 0 and T),
    solved for the coefficients of p(t) − p0 = Σ c_k t^k. Returns (10, n_axes)."""
    a = np.zeros((10, 10))
    for row, t in enumerate((0.0, duration_s)):
        for order in range(5):
            for k in range(order, 10):
                a[5 * row + order, k] = (math.factorial(k) // math.factorial(k - order)
                                         * t ** (k - order))
    b = np.zeros((10, delta.size))
    b[5] = delta
    return np.linalg.solve(a, b)


def test_closed_form_equals_the_10x10_boundary_value_solve() -> None:
    for ref in _random_references(20, seed=11):
        coeffs = _boundary_solve_coefficients(ref.goal - ref.start, ref.duration_s)
        poly = [Polynomial(coeffs[:, axis]) for axis in range(3)]
        for t in np.linspace(0.0, ref.duration_s, 17):
            for order in range(5):
                expected = np.array([(p.deriv(order) if order else p)(t) for p in poly])
                if order == 0:
                    expected = expected + ref.start
                assert np.allclose(_value(ref, float(t), order), expected, rtol=1e-9,
                                   atol=1e-9), (ref, t, order)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_every_derivative_matches_central_finite_differences(order: int) -> None:
    rng = np.random.default_rng(100 + order)
    for ref in _random_references(10, seed=order):
        # truncation ~ h² f⁽ᵏ⁺²⁾ / 6, about (h/T)² × 10³ of the scale; rounding ~ 1e-16 T / h
        h = 2e-5 * ref.duration_s
        times = rng.uniform(2 * h, ref.duration_s - 2 * h, 25)
        scale = max(float(np.max(np.abs(_value(ref, float(t), order))))
                    for t in np.linspace(0.0, ref.duration_s, 101))
        for t in times:
            fd = (_value(ref, t + h, order - 1) - _value(ref, t - h, order - 1)) / (2 * h)
            exact = _value(ref, float(t), order)
            assert np.max(np.abs(fd - exact)) <= 1e-6 * max(1.0, scale), (ref, t, order)


def test_sample_agrees_with_derivative() -> None:
    for ref in _random_references(5, seed=5):
        for t in np.linspace(-1.0, ref.duration_s + 1.0, 23):
            p, v, a = ref.sample(float(t))
            for order, value in enumerate((p, v, a)):
                assert np.allclose(value, ref.derivative(float(t), order), rtol=1e-12,
                                   atol=1e-12)


@pytest.mark.parametrize("axes", [1, 2, 3, 4, 7])
def test_sample_is_the_same_for_any_number_of_axes(axes: int) -> None:
    # 3 axes take an unrolled path, the others a loop: both must give the derivatives.
    rng = np.random.default_rng(axes)
    ref = rest_to_rest(rng.uniform(-3, 3, axes), rng.uniform(-3, 3, axes), 4.0)
    for t in (-1.0, 0.3, 1.7, 2.0, 3.9, 4.0, 6.0):
        for order, value in enumerate(ref.sample(t)):
            assert value.shape == (axes,)
            assert np.allclose(value, ref.derivative(t, order), rtol=1e-13, atol=1e-13)


def test_ends_are_at_rest_at_start_and_goal() -> None:
    ref = rest_to_rest([0.5, -1.0, 2.0], [1.5, 1.0, 0.0], 5.0)
    for t, where in ((0.0, ref.start), (ref.duration_s, ref.goal)):
        p, v, a = ref.sample(t)
        assert np.array_equal(p, where)
        assert not v.any() and not a.any() and not ref.jerk(t).any() and not ref.snap(t).any()


@pytest.mark.parametrize("t", [-1e9, -3.0, -1e-12, 5.0 + 1e-12, 7.0, 1e9, math.inf, -math.inf])
def test_t_is_clamped_to_the_duration(t: float) -> None:
    ref = rest_to_rest([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], 5.0)
    end = ref.start if t < 0 else ref.goal
    p, v, a = ref.sample(t)
    assert np.array_equal(p, end) and not v.any() and not a.any()
    assert not ref.jerk(t).any() and not ref.snap(t).any()
    assert np.array_equal(ref.derivative(t, 0), end)


def test_nan_time_is_refused() -> None:
    with pytest.raises(ValueError, match="nan"):
        rest_to_rest([0.0], [1.0], 1.0).sample(math.nan)


def test_the_originals_worked_example() -> None:
    # aa §6.6: (0,0,0,1) to (1,2,3,1.5) at 0.5 m/s gives T = √14 / 0.5 = 7.4833 s; at T/2 the
    # position is (0.5, 1.0, 1.5), yaw 1.25, velocity (0.3289, 0.6577, 0.9866), acceleration 0.
    start, goal = np.array([0.0, 0.0, 0.0, 1.0]), np.array([1.0, 2.0, 3.0, 1.5])
    duration = duration_for(float(np.linalg.norm(goal[:3] - start[:3])), 0.5, 1.0)
    assert duration == pytest.approx(7.4833, abs=1e-4)
    p, v, a = rest_to_rest(start, goal, duration).sample(duration / 2)
    assert p == pytest.approx([0.5, 1.0, 1.5, 1.25], abs=1e-12)
    assert v[:3] == pytest.approx([0.3289, 0.6577, 0.9866], abs=1e-4)
    assert a == pytest.approx([0.0] * 4, abs=1e-12)


def test_outputs_are_fresh_arrays() -> None:
    ref = rest_to_rest([0.0, 0.0], [1.0, 1.0], 2.0)
    for t in (-1.0, 1.0, 3.0):
        for arr in ref.sample(t):
            arr += 100.0
    assert np.array_equal(ref.sample(0.0)[0], [0.0, 0.0])
    assert np.array_equal(ref.sample(5.0)[0], [1.0, 1.0])
    ref.start[0] = 9.0
    assert ref.start[0] == 0.0


def test_any_number_of_axes_and_the_protocol() -> None:
    ref = rest_to_rest([1.0], [2.0], 1.0)
    assert ref.sample(0.5)[0] == pytest.approx([1.5])
    assert isinstance(ref, ReferenceTrajectory)
    assert "RestToRest(start=[1.0]" in repr(ref)


@pytest.mark.parametrize(("start", "goal", "duration", "message"), [
    ([0.0, 0.0], [1.0, 1.0, 1.0], 1.0, "same length"),
    ([[0.0]], [[1.0]], 1.0, "1-D"),
    ([], [], 1.0, "non-empty"),
    ([0.0, math.nan], [1.0, 1.0], 1.0, "finite"),
    ([0.0], [1.0], 0.0, "duration_s must be positive"),
    ([0.0], [1.0], math.inf, "duration_s must be positive and finite"),
])
def test_invalid_references_are_refused(start: list[float], goal: list[float], duration: float,
                                        message: str) -> None:
    with pytest.raises(ValueError, match=message):
        rest_to_rest(start, goal, duration)


def test_profile_refuses_orders_beyond_snap() -> None:
    with pytest.raises(ValueError, match="order must be 0 to 4"):
        profile(0.5, 5)


# ---- the duration rule ---------------------------------------------------------------------

@pytest.mark.parametrize(("distance", "speed", "min_duration", "expected"), [
    (3.0, 0.3, 4.0, 10.0),   # distance / speed wins
    (0.6, 0.3, 4.0, 4.0),    # the minimum wins
    (0.0, 0.3, 4.0, 4.0),    # no move: still the minimum
    (1.2, 0.3, 4.0, 4.0),    # the tie
])
def test_duration_is_the_larger_of_distance_over_speed_and_the_minimum(
        distance: float, speed: float, min_duration: float, expected: float) -> None:
    assert duration_for(distance, speed, min_duration) == pytest.approx(expected, rel=1e-15)


def test_duration_defaults_are_the_deployed_pick_place_polynomial() -> None:
    assert (TrajectoryConfig().average_speed_m_s, TrajectoryConfig().min_duration_s) == (0.3, 4.0)
    assert duration_for(6.0) == pytest.approx(20.0)
    assert duration_for(0.3) == 4.0


@pytest.mark.parametrize(("args", "message"), [
    ((1.0, 0.0, 4.0), "average_speed_m_s must be in"),
    ((1.0, 2.0, 4.0), "average_speed_m_s must be in"),   # the original requires < 2
    ((1.0, 0.3, 0.01), "min_duration_s must exceed"),    # ... and min_tf > 0.01
    ((-1.0, 0.3, 4.0), "distance_m must be non-negative"),
    ((math.nan, 0.3, 4.0), "distance_m must be non-negative"),
])
def test_invalid_duration_settings_are_refused(args: tuple[float, float, float],
                                               message: str) -> None:
    with pytest.raises(ValueError, match=message):
        duration_for(*args)


# ---- jerk and snap for the controller's feed-forward ---------------------------------------------

class _SampleOnly:
    """A reference that only samples p, v, a (as the behaviors' own references may)."""

    def __init__(self, ref: RestToRest) -> None:
        self._ref = ref
        self.duration_s = ref.duration_s

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._ref.sample(t)


def test_jerk_and_snap_are_the_references_own_when_it_has_them() -> None:
    ref = rest_to_rest([0.0, 1.0, 2.0], [1.0, -1.0, 2.5], 3.0)
    for t in (-0.5, 0.4, 1.5, 2.9, 4.0):
        jerk, snap = jerk_and_snap(ref, t)
        np.testing.assert_array_equal(jerk, ref.jerk(t))
        np.testing.assert_array_equal(snap, ref.snap(t))


def test_jerk_and_snap_fall_back_on_central_differences() -> None:
    """Within 0.3 % of the peak jerk and 4 % of the peak snap on a 2 s reference (the shortest
    the missions fly) with the default step, a 50 Hz tick, over and beyond the reference."""
    assert DIFFERENCE_STEP_S == 0.02
    ref = rest_to_rest([0.0, 0.0, 0.0], [0.43, 0.0, -0.2], 2.0)
    times = np.linspace(-0.1, 2.1, 221)
    peak_jerk = max(float(np.max(np.abs(ref.jerk(t)))) for t in times)
    peak_snap = max(float(np.max(np.abs(ref.snap(t)))) for t in times)
    for t in times:
        jerk, snap = jerk_and_snap(_SampleOnly(ref), float(t))
        assert np.max(np.abs(jerk - ref.jerk(t))) <= 0.003 * peak_jerk
        assert np.max(np.abs(snap - ref.snap(t))) <= 0.04 * peak_snap
