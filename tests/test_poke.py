"""The poking grasp trajectory (paper section III-C 2): exact derivatives against finite
differences, the shape of the sin⁴ waveform (one-sided, periodic, at rest between pokes), the
smooth join after a rest-to-rest approach, and refused settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missionlang.control.config import PokeConfig
from missionlang.control.poke import PokeTrajectory, poke, poke_offset
from missionlang.control.trajectory import ReferenceTrajectory, rest_to_rest


def _random_pokes(n: int, seed: int) -> list[PokeTrajectory]:
    rng = np.random.default_rng(seed)
    pokes = []
    for _ in range(n):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        v = rng.normal(size=3) * 0.1
        v -= (v @ d) * d  # parallel to the object
        pokes.append(poke(rng.uniform(-2, 2, 3), d, rng.uniform(0.01, 0.2),
                          rng.uniform(0.05, 2.0), parallel_velocity_m_s=v,
                          start_time_s=rng.uniform(-1.0, 3.0)))
    return pokes


def _value(traj: PokeTrajectory, t: float, order: int) -> np.ndarray:
    if order <= 2:
        return traj.sample(t)[order]
    return traj.jerk(t) if order == 3 else traj.snap(t)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_every_derivative_matches_central_finite_differences(order: int) -> None:
    rng = np.random.default_rng(200 + order)
    for traj in _random_pokes(10, seed=order):
        # The waveform's time scale is its period; h = 2e-5 of it keeps the truncation error
        # (~ h² f⁽ᵏ⁺²⁾ / 6 ≈ (2π h / period)² / 6 of the scale) near 1e-8.
        h = 2e-5 * traj.period_s
        scale = max(float(np.max(np.abs(_value(traj, t, order))))
                    for t in traj.start_time_s + np.linspace(0.0, traj.period_s, 201))
        for tau in rng.uniform(2 * h, 3 * traj.period_s, 25):
            t = traj.start_time_s + float(tau)
            fd = (_value(traj, t + h, order - 1) - _value(traj, t - h, order - 1)) / (2 * h)
            exact = _value(traj, t, order)
            assert np.max(np.abs(fd - exact)) <= 1e-6 * max(1.0, scale), (traj, t, order)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_scalar_offset_derivatives_match_finite_differences(order: int) -> None:
    amplitude, frequency = 0.07, 0.2
    h = 2e-5 / frequency
    scale = max(abs(poke_offset(float(tau), amplitude, frequency, order))
                for tau in np.linspace(0.0, 1.0 / frequency, 401))
    for tau in np.linspace(3 * h, 2.0 / frequency, 97):
        fd = (poke_offset(tau + h, amplitude, frequency, order - 1)
              - poke_offset(tau - h, amplitude, frequency, order - 1)) / (2 * h)
        exact = poke_offset(tau, amplitude, frequency, order)
        assert abs(fd - exact) <= 1e-6 * max(1.0, scale)


def test_offset_equals_the_originals_formulas() -> None:
    # aa §6.6 with ω = 2πν and ν = f / 2: n = a sin⁴(ωτ), ṅ = 4aω sin³ cos, n̈ = 12aω² sin² − 16ω² n
    a, f = 0.05, 0.5
    w = 2 * math.pi * (f / 2)
    for tau in np.linspace(0.0, 5.0, 41):
        s, c = math.sin(w * tau), math.cos(w * tau)
        n = a * s ** 4
        assert poke_offset(tau, a, f, 0) == pytest.approx(n, abs=1e-15)
        assert poke_offset(tau, a, f, 1) == pytest.approx(4 * a * w * s ** 3 * c, abs=1e-15)
        assert poke_offset(tau, a, f, 2) == pytest.approx(
            12 * a * w * w * s * s - 16 * w * w * n, abs=1e-14)


def test_sample_agrees_with_derivative() -> None:
    for traj in _random_pokes(5, seed=9):
        for t in traj.start_time_s + np.linspace(-2.0, 3 * traj.period_s, 31):
            for order, value in enumerate(traj.sample(float(t))):
                assert np.allclose(value, traj.derivative(float(t), order), rtol=1e-12,
                                   atol=1e-12)


@pytest.mark.parametrize("axes", [1, 2, 3, 4])
def test_sample_is_the_same_for_any_number_of_axes(axes: int) -> None:
    # 3 axes take an unrolled path, the others a loop: both must give the derivatives.
    rng = np.random.default_rng(axes)
    d = np.eye(axes)[0]
    v = np.zeros(axes)
    v[1:] = rng.normal(size=axes - 1)
    traj = poke(rng.uniform(-1, 1, axes), d, 0.05, 0.5, parallel_velocity_m_s=v,
                start_time_s=0.5)
    for t in (-1.0, 0.5, 0.9, 1.5, 2.5, 4.2):
        for order, value in enumerate(traj.sample(t)):
            assert value.shape == (axes,)
            assert np.allclose(value, traj.derivative(t, order), rtol=1e-13, atol=1e-13)


def test_motion_is_constant_parallel_and_one_sided_periodic_perpendicular() -> None:
    for traj in _random_pokes(5, seed=21):
        d, v, c = traj.direction, traj.parallel_velocity_m_s, traj.centre_m
        for tau in np.linspace(0.0, 4 * traj.period_s, 157):
            p, vel, acc = traj.sample(traj.start_time_s + float(tau))
            offset = p - c - v * tau
            along = float(offset @ d)
            # only the poke direction moves beyond the constant parallel drift
            assert np.allclose(offset, along * d, atol=1e-12)
            assert -1e-15 <= along <= traj.amplitude_m + 1e-15  # never behind the stand-off
            assert np.allclose(vel - v, (vel @ d) * d, atol=1e-12)
            assert np.allclose(acc, (acc @ d) * d, atol=1e-12)
            later = traj.sample(traj.start_time_s + float(tau) + traj.period_s)[0]
            assert np.allclose(later - v * traj.period_s, p, atol=1e-12)  # period 1 / f


def test_each_poke_reaches_the_amplitude_and_ends_at_rest_at_the_stand_off() -> None:
    traj = poke([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], 0.07, 0.2)
    w = math.pi * 0.2
    for k in range(1, 4):
        t_mid = (k - 0.5) * traj.period_s
        assert traj.sample(t_mid)[0] == pytest.approx([0.0, 0.07, 1.0], abs=1e-15)
        t_end = k * traj.period_s
        p, v, a = traj.sample(t_end)
        assert p == pytest.approx([0.0, 0.0, 1.0], abs=1e-15)
        assert np.max(np.abs(v)) < 1e-15 and np.max(np.abs(a)) < 1e-15
        assert np.max(np.abs(traj.jerk(t_end))) < 1e-15
        assert traj.snap(t_end)[1] == pytest.approx(24 * 0.07 * w ** 4, rel=1e-12)


def test_peak_speed() -> None:
    traj = poke([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05, 0.5)
    speeds = [abs(traj.sample(float(t))[1][0]) for t in np.linspace(0.0, 2.0, 20001)]
    assert max(speeds) == pytest.approx(traj.peak_speed_m_s, rel=1e-6)


def test_before_the_start_the_offset_is_zero_and_the_start_is_smooth_to_jerk() -> None:
    traj = poke([1.0, 2.0, 3.0], [1.0, 0.0, 0.0], 0.07, 0.2, start_time_s=10.0)
    p, v, a = traj.sample(5.0)
    assert np.array_equal(p, [1.0, 2.0, 3.0]) and not v.any() and not a.any()
    eps = 1e-4
    for order, bound in ((0, 1e-15), (1, 1e-11), (2, 1e-7), (3, 1e-3)):
        assert np.max(np.abs(traj.derivative(10.0 + eps, order) - traj.derivative(10.0, order)
                             )) < bound, order


def test_joins_a_rest_to_rest_approach_continuously_up_to_jerk() -> None:
    approach = rest_to_rest([0.0, 0.0, 1.0], [0.5, 0.0, 1.2], 4.0)
    pk = poke(approach.goal, [1.0, 0.0, 0.0], start_time_s=approach.duration_s)
    t = approach.duration_s
    for order in range(4):
        assert np.allclose(approach.derivative(t, order), pk.derivative(t, order), atol=1e-15)
        assert np.allclose(approach.derivative(t - 1e-6, order),
                           pk.derivative(t + 1e-6, order), atol=1e-5), order
    assert isinstance(pk, ReferenceTrajectory) and pk.duration_s == math.inf


def test_direction_is_normalised_and_defaults_come_from_the_config() -> None:
    traj = poke([0.0, 0.0, 0.0], [0.0, 3.0, 4.0])
    assert traj.direction == pytest.approx([0.0, 0.6, 0.8])
    assert (traj.amplitude_m, traj.frequency_hz) == (PokeConfig().amplitude_m,
                                                     PokeConfig().frequency_hz)
    assert (PokeConfig().amplitude_m, PokeConfig().frequency_hz) == (0.07, 0.2)
    assert traj.period_s == pytest.approx(5.0)
    assert "PokeTrajectory(centre_m=[0.0, 0.0, 0.0]" in repr(traj)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"direction": [0.0, 0.0, 0.0]}, "direction must be a non-zero"),
    ({"direction": [1.0, 0.0]}, "direction must have the length"),
    ({"amplitude_m": -0.01}, "amplitude_m must be non-negative"),
    ({"frequency_hz": 0.0}, "frequency_hz must be positive"),
    ({"centre_m": [0.0, math.nan, 0.0]}, "centre_m must be a finite"),
    ({"parallel_velocity_m_s": [0.1, 0.1, 0.0]}, "along the poke direction"),
    ({"parallel_velocity_m_s": [0.1, 0.0]}, "parallel_velocity_m_s must be a finite vector"),
    ({"start_time_s": math.inf}, "start_time_s must be finite"),
])
def test_invalid_pokes_are_refused(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"centre_m": [0.0, 0.0, 0.0], "direction": [1.0, 0.0, 0.0],
                               "amplitude_m": 0.05, "frequency_hz": 0.5}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        poke(**args)  # type: ignore[arg-type]


def test_orders_and_nan() -> None:
    with pytest.raises(ValueError, match="order must be 0 to 4"):
        poke_offset(1.0, 0.05, 0.5, 5)
    with pytest.raises(ValueError, match="nan"):
        poke([0.0], [1.0]).sample(math.nan)
