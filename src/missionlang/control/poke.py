"""The poking grasp trajectory (paper section III-C 2; the original's "poke noise", aa §6.6).

Owns :class:`PokeTrajectory` and :func:`poke`: close to the object, a reference that is
constant (or moves at a constant velocity) in the plane parallel to the object and moves
periodically along the unit ``direction`` perpendicular to it, towards the object:

    p(t) = c + v_∥ (t − t0) + d · n(t − t0),    n(τ) = A sin⁴(π f τ) for τ ≥ 0, 0 before,

with A = ``amplitude_m``, f = ``frequency_hz`` (pokes per second), d the direction and t0
``start_time_s``. Position, velocity, acceleration, jerk and snap are exact (closed form).

Why sin⁴, the original's waveform (aa summary item 4 and §6.6), rather than a sine:

* n ∈ [0, A]: every cycle pushes from the stand-off towards the object and comes back, never
  behind the stand-off, matching the paper's "push during the first half cycle, pull back
  before the next one".
* sin⁴ ~ (π f τ)⁴ at τ = 0: n and its derivatives 1-3 are zero at the start, so appending it
  to a rest-to-rest reference that ends at the stand-off (derivatives 1-4 zero,
  :mod:`missionlang.control.trajectory`) keeps position to jerk continuous; a plain sine
  would start with a velocity step of 2πfA, and sin² with an acceleration step.
* Each cycle ends at rest at the stand-off (n = ṅ = n̈ = n⃛ = 0 at τ = k/f), giving the
  vehicle a still moment to correct its attitude and position between pokes.

The frequency is the poke rate. The original writes a·sin⁴(2πν τ), which pokes at 2ν; its ν
converts to ``frequency_hz = 2ν`` (:class:`~missionlang.control.config.PokeConfig`). The
original also had an optional vertical poke with its own amplitude and frequency (zero on the
deployed Matrice, aa §7.2); it is not modelled here.

Imports numpy, :mod:`missionlang.control.config` and the trajectory types; must not import the
controllers, the estimators, the interpreter, the runner, the adapters or the CLI.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from missionlang.control.config import PokeConfig
from missionlang.control.trajectory import FloatArray, Sample

__all__ = ["PokeTrajectory", "poke", "poke_offset"]

_DEFAULTS = PokeConfig()
# |v_∥ · d| allowed, relative to max(1 m/s, |v_∥|): rounding of a vector the caller built
# orthogonal, not a real component along the poke.
_ORTHOGONALITY_TOLERANCE = 1e-9


def poke_offset(tau_s: float, amplitude_m: float, frequency_hz: float, order: int = 0) -> float:
    """The scalar poke offset n(τ) = A sin⁴(π f τ) or its ``order``-th derivative (0-4) at
    ``tau_s`` seconds after the poke started; 0 before it (τ < 0)."""
    if order not in (0, 1, 2, 3, 4):
        raise ValueError(f"order must be 0 to 4, got {order!r}")
    if tau_s <= 0.0:
        return 0.0
    w = math.pi * frequency_hz
    s = math.sin(w * tau_s)
    c = math.cos(w * tau_s)
    s2 = s * s
    if order == 0:
        return amplitude_m * s2 * s2
    if order == 1:
        return 4.0 * amplitude_m * w * s2 * s * c
    if order == 2:
        # d/dτ (4 A w S³ C) = 4 A w² (3 S² C² − S⁴) = A w² (12 S² − 16 S⁴), using C² = 1 − S²
        return amplitude_m * w * w * s2 * (12.0 - 16.0 * s2)
    if order == 3:
        return 8.0 * amplitude_m * w * w * w * s * c * (3.0 - 8.0 * s2)
    return 8.0 * amplitude_m * w ** 4 * (3.0 - 30.0 * s2 + 32.0 * s2 * s2)


class PokeTrajectory:
    """The poking reference; never ends (``duration_s`` is ``math.inf``).

    Built by :func:`poke`. Returned arrays are new each call.
    """

    __slots__ = ("_centre", "_direction", "_parallel", "_centre_list", "_direction_list",
                 "_parallel_list", "_three", "_amplitude_m", "_frequency_hz", "_w",
                 "_start_time_s")

    def __init__(self, centre_m: ArrayLike, direction: ArrayLike, amplitude_m: float,
                 frequency_hz: float, *, parallel_velocity_m_s: ArrayLike | None = None,
                 start_time_s: float = 0.0) -> None:
        PokeConfig(amplitude_m, frequency_hz)  # validates, with the config's messages
        centre = np.array(centre_m, dtype=np.float64)
        if centre.ndim != 1 or centre.size == 0 or not np.isfinite(centre).all():
            raise ValueError(f"centre_m must be a finite non-empty 1-D vector, got {centre_m!r}")
        d = np.array(direction, dtype=np.float64)
        if d.shape != centre.shape:
            raise ValueError(f"direction must have the length of centre_m ({centre.size}), "
                             f"got shape {d.shape}")
        norm = float(np.linalg.norm(d))
        if not (math.isfinite(norm) and norm > 0.0):
            raise ValueError(f"direction must be a non-zero finite vector, got {direction!r}")
        d = d / norm
        if parallel_velocity_m_s is None:
            v = np.zeros_like(centre)
        else:
            v = np.array(parallel_velocity_m_s, dtype=np.float64)
            if v.shape != centre.shape or not np.isfinite(v).all():
                raise ValueError("parallel_velocity_m_s must be a finite vector of the length "
                                 f"of centre_m ({centre.size}), got {parallel_velocity_m_s!r}")
            along = float(v @ d)
            if abs(along) > _ORTHOGONALITY_TOLERANCE * max(1.0, float(np.linalg.norm(v))):
                raise ValueError(
                    f"parallel_velocity_m_s has a component {along:.3g} m/s along the poke "
                    "direction; it must be parallel to the object (orthogonal to direction). "
                    "Hint: subtract (v . d) d from it")
        if not math.isfinite(start_time_s):
            raise ValueError(f"start_time_s must be finite, got {start_time_s!r}")
        self._centre, self._direction, self._parallel = centre, d, v
        self._centre_list: list[float] = centre.tolist()
        self._direction_list: list[float] = d.tolist()
        self._parallel_list: list[float] = v.tolist()
        # x, y, z unrolled, as in RestToRest.sample: half the time of the loops.
        self._three: tuple[float, ...] | None = (
            (*self._centre_list, *self._parallel_list, *self._direction_list)
            if centre.size == 3 else None)
        self._amplitude_m = float(amplitude_m)
        self._frequency_hz = float(frequency_hz)
        self._w = math.pi * self._frequency_hz
        self._start_time_s = float(start_time_s)

    @property
    def duration_s(self) -> float:
        return math.inf

    @property
    def centre_m(self) -> FloatArray:
        """The stand-off position at ``start_time_s`` (the poke's zero offset)."""
        return self._centre.copy()

    @property
    def direction(self) -> FloatArray:
        """Unit vector of the poke, towards the object."""
        return self._direction.copy()

    @property
    def parallel_velocity_m_s(self) -> FloatArray:
        return self._parallel.copy()

    @property
    def amplitude_m(self) -> float:
        return self._amplitude_m

    @property
    def frequency_hz(self) -> float:
        return self._frequency_hz

    @property
    def start_time_s(self) -> float:
        return self._start_time_s

    @property
    def period_s(self) -> float:
        """Time between pokes, 1 / f."""
        return 1.0 / self._frequency_hz

    @property
    def peak_speed_m_s(self) -> float:
        """Largest poke speed, (3√3 / 4) A π f, reached where tan²(π f τ) = 3."""
        return 0.75 * math.sqrt(3.0) * self._amplitude_m * self._w

    def __repr__(self) -> str:
        return (f"PokeTrajectory(centre_m={self._centre.tolist()}, "
                f"direction={self._direction.tolist()}, amplitude_m={self._amplitude_m!r}, "
                f"frequency_hz={self._frequency_hz!r}, start_time_s={self._start_time_s!r})")

    def sample(self, t: float) -> Sample:
        """(position, velocity, acceleration) at time ``t`` (s)."""
        tau = t - self._start_time_s
        if tau != tau:
            raise ValueError("t must be a number, got nan")
        d, v = self._direction_list, self._parallel_list
        if tau <= 0.0:
            n0 = n1 = n2 = 0.0
        else:
            a, w = self._amplitude_m, self._w
            s = math.sin(w * tau)
            c = math.cos(w * tau)
            s2 = s * s
            n0 = a * s2 * s2
            n1 = 4.0 * a * w * s2 * s * c
            n2 = a * w * w * s2 * (12.0 - 16.0 * s2)
        three = self._three
        if three is not None:
            x, y, z, vx, vy, vz, dx, dy, dz = three
            return (np.array((x + vx * tau + dx * n0, y + vy * tau + dy * n0,
                              z + vz * tau + dz * n0)),
                    np.array((vx + dx * n1, vy + dy * n1, vz + dz * n1)),
                    np.array((dx * n2, dy * n2, dz * n2)))
        return (np.array([p + vi * tau + di * n0
                          for p, vi, di in zip(self._centre_list, v, d, strict=True)]),
                np.array([vi + di * n1 for vi, di in zip(v, d, strict=True)]),
                np.array([di * n2 for di in d]))

    def derivative(self, t: float, order: int) -> FloatArray:
        """The ``order``-th time derivative (0 position ... 4 snap) at ``t`` (s)."""
        tau = t - self._start_time_s
        if tau != tau:
            raise ValueError("t must be a number, got nan")
        n = poke_offset(tau, self._amplitude_m, self._frequency_hz, order)
        out = self._direction * n
        if order == 0:
            out += self._centre + self._parallel * tau
        elif order == 1:
            out += self._parallel
        return out

    def jerk(self, t: float) -> FloatArray:
        """Third derivative (m/s³) at ``t``."""
        return self.derivative(t, 3)

    def snap(self, t: float) -> FloatArray:
        """Fourth derivative (m/s⁴) at ``t``."""
        return self.derivative(t, 4)


def poke(centre_m: ArrayLike, direction: ArrayLike,
         amplitude_m: float = _DEFAULTS.amplitude_m,
         frequency_hz: float = _DEFAULTS.frequency_hz, *,
         parallel_velocity_m_s: ArrayLike | None = None,
         start_time_s: float = 0.0) -> PokeTrajectory:
    """The poking grasp reference about ``centre_m`` along ``direction`` (towards the object).

    Defaults: 0.07 m at 0.2 pokes per second, the original's deployed Matrice values
    (aa §7.2, forward noise 0.07 m at ν = 0.1 Hz; see :class:`PokeConfig`). To poke after a
    rest-to-rest approach ``ref``, use ``poke(ref.goal, d, start_time_s=t_start +
    ref.duration_s)``: the join is continuous up to jerk.
    """
    return PokeTrajectory(centre_m, direction, amplitude_m, frequency_hz,
                          parallel_velocity_m_s=parallel_velocity_m_s, start_time_s=start_time_s)
