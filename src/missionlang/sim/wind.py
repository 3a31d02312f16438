"""Wind and air drag on the simulated vehicle (issue 5, items 1 and 6; docs/vehicle.md).

Owns :class:`WindConfig` and :class:`WindModel`. The air velocity is the world file's steady
wind plus a gust: a first-order Gauss-Markov (Ornstein-Uhlenbeck) process per axis with the
world's ``gust_std`` as its stationary standard deviation and ``gust_time_constant_s`` as its
correlation time, advanced in blocks of ``update_period_s`` from a seeded generator, plus any
injected ``wind_gust`` fault. The force on the vehicle is drag against the air velocity
relative to the body: a linear term (a quadrotor's rotor drag, which dominates at these
speeds) and a quadratic one (the frame's form drag).

Deterministic: the gust draws come from ``random.Random(seed)`` in block order. Imports the
standard library only; must not import the interpreter, runner, adapters, CLI or cv2.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

__all__ = ["AIR_DENSITY_KG_M3", "WindConfig", "WindModel"]

AIR_DENSITY_KG_M3 = 1.225  # ISA sea level


@dataclass(frozen=True)
class WindConfig:
    """Wind and drag (mine unless said: the world file gives the speeds)."""

    steady_m_s: tuple[float, float] = (0.0, 0.0)  # (x, z), the world file's wind
    gust_std_m_s: float = 0.0  # the world file's gust_std
    gust_time_constant_s: float = 2.0
    update_period_s: float = 0.01  # the gust is piecewise constant over 10 ms blocks
    # kg/s: rotor drag, force per m/s of relative air speed. Linear rotor drag of a few
    # tenths of a newton per m/s is the usual magnitude for a 2-3 kg multirotor (mine: 0.3).
    linear_drag_kg_s: float = 0.3
    # m^2: drag coefficient times frontal area of the frame, arm and battery (mine: 0.05).
    drag_area_m2: float = 0.05

    def __post_init__(self) -> None:
        for name in ("gust_std_m_s", "linear_drag_kg_s", "drag_area_m2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite, got {value!r}")
        for name in ("gust_time_constant_s", "update_period_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        if len(self.steady_m_s) != 2 or not all(math.isfinite(v) for v in self.steady_m_s):
            raise ValueError(f"steady_m_s must be two finite numbers, got {self.steady_m_s!r}")


class WindModel:
    """The air velocity over time and the drag it puts on a body."""

    def __init__(self, config: WindConfig | None = None, *, seed: int = 0) -> None:
        self.config = config if config is not None else WindConfig()
        cfg = self.config
        self._rng = random.Random(seed)
        self._decay = math.exp(-cfg.update_period_s / cfg.gust_time_constant_s)
        self._kick = cfg.gust_std_m_s * math.sqrt(1.0 - self._decay * self._decay)
        self._block = -1
        # Start the gust from its stationary distribution, so a run has no warm-up.
        self._gust = (cfg.gust_std_m_s * self._rng.gauss(0.0, 1.0),
                      cfg.gust_std_m_s * self._rng.gauss(0.0, 1.0))
        self.extra_m_s = (0.0, 0.0)  # injected gusts (the wind_gust fault)
        self._half_rho_cda = 0.5 * AIR_DENSITY_KG_M3 * cfg.drag_area_m2
        self._linear = cfg.linear_drag_kg_s
        self._cached_block = -2  # drag_at's: the block of its air velocity, and that velocity
        self._cached_extra = self.extra_m_s
        self._cached_air = (0.0, 0.0)

    @property
    def linear_drag_kg_s(self) -> float:
        """The linear drag coefficient (N per m/s of relative air speed)."""
        return self._linear

    @property
    def half_rho_cda_kg_m(self) -> float:
        """rho C_d A / 2: the quadratic drag is this times |v_rel| v_rel."""
        return self._half_rho_cda

    def block_of(self, t_s: float) -> int:
        """The gust block ``t_s`` falls in (the gust is constant within one)."""
        return math.floor(t_s / self.config.update_period_s + 1e-9)

    def air_velocity_m_s(self, t_s: float) -> tuple[float, float]:
        """The air velocity at ``t_s`` (call with non-decreasing times)."""
        cfg = self.config
        block = self.block_of(t_s)
        if cfg.gust_std_m_s > 0.0:
            while self._block < block:
                self._block += 1
                gx, gz = self._gust
                self._gust = (self._decay * gx + self._kick * self._rng.gauss(0.0, 1.0),
                              self._decay * gz + self._kick * self._rng.gauss(0.0, 1.0))
        else:
            self._block = block
        sx, sz = cfg.steady_m_s
        ex, ez = self.extra_m_s
        return sx + self._gust[0] + ex, sz + self._gust[1] + ez

    def drag_n(self, t_s: float, velocity_m_s: tuple[float, float]) -> tuple[float, float]:
        """The drag force on a body moving at ``velocity_m_s`` through the air at ``t_s``."""
        return self.drag_at(t_s, velocity_m_s[0], velocity_m_s[1])

    def drag_at(self, t_s: float, vx: float, vz: float) -> tuple[float, float]:
        """:meth:`drag_n` without the tuple (it runs every physics step): the air velocity is
        worked out again only when ``t_s`` enters a new gust block, or the injected gust
        changed."""
        block = self.block_of(t_s)
        if block != self._cached_block or self.extra_m_s is not self._cached_extra:
            self._cached_air = self.air_velocity_m_s(t_s)
            self._cached_block, self._cached_extra = block, self.extra_m_s
        ax, az = self._cached_air
        rx, rz = ax - vx, az - vz
        k = self._linear + self._half_rho_cda * math.sqrt(rx * rx + rz * rz)
        return k * rx, k * rz
