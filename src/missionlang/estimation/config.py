"""Settings of the online system-identification estimators (paper section IV) and their checks.

Owns the typed, frozen config dataclasses of the thrust-gain, roll/pitch-bias and
contact-force estimators, the deployed presets of the original, the gravity constant, and the
input checks the estimators share (finite scalars and 3-vectors). Every number cites where it
comes from: ``aa §x`` is a section of ../shared/reference/aerial_autonomy.md (the paper's original
C++ code), ``paper`` is ../shared/reference/paper.md; "mine" marks a value chosen here.

Imports numpy only; must not import the estimators themselves, the control package, the
interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "GRAVITY_M_S2",
    "ThrustGainConfig",
    "AttitudeBiasConfig",
    "ContactForceConfig",
    "MATRICE_THRUST_GAIN",
    "SIMULATOR_THRUST_GAIN",
    "MATRICE_ATTITUDE_BIAS",
    "SENSOR_PLACE_CONTACT_FORCE",
    "require_finite",
    "require_vector3",
]

#: Gravity magnitude. The original hard-codes 9.81 (aa §6 notation, §10 item 10); the paper's
#: g = (0, 0, -9.81) (eq. 2). World z points up, so the gravity vector is (0, 0, -GRAVITY_M_S2).
GRAVITY_M_S2 = 9.81


# ----------------------------------------------------------------------------- input checks

def require_finite(name: str, value: float) -> float:
    """``value`` as a float, or ValueError naming ``name`` if it is not a finite real number."""
    if type(value) is float and math.isfinite(value):  # the common case, checked first
        return value
    if isinstance(value, bool):  # True would silently be 1.0
        raise ValueError(f"{name} must be a finite number, got the bool {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number!r}")
    return number


def require_vector3(name: str, value: Any) -> npt.NDArray[np.float64]:
    """``value`` as a fresh float64 array of shape (3,), or ValueError naming ``name``."""
    if type(value) is tuple and len(value) == 3 and all(
            type(v) is float and math.isfinite(v) for v in value):
        return np.array(value)  # the estimators' every-tick case: a tuple of three floats
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if array.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


def _check_mixing_gain(name: str, gain: float) -> None:
    require_finite(name, gain)
    if not 0.0 <= gain <= 1.0:
        # the original's CHECK message (aa §6.7), with the offending value added
        raise ValueError(f"{name} should be between 0 and 1, got {gain!r}")


def _check_delay(name: str, ticks: int) -> None:
    if isinstance(ticks, bool) or not isinstance(ticks, (int, np.integer)):
        raise ValueError(f"{name} must be an int number of ticks, got {ticks!r}")
    if ticks < 1:
        # aa §6.7: "Buffer size should be atleast 1"; a zero-length buffer would pair a
        # measurement with a command that has not been sent yet
        raise ValueError(f"{name} (the command delay buffer) should be at least 1 tick, "
                         f"got {ticks!r}")


# ----------------------------------------------------------------------------- configs

@dataclass(frozen=True)
class ThrustGainConfig:
    """Thrust-gain estimator (paper eq. 11-12, aa §6.7).

    kt maps the autopilot's normalised thrust command u (0-100 on the DJI autopilot, paper
    section IV-A) to body-z acceleration: its unit is m/s^2 per unit of command, with the mass
    folded in (so a payload lowers it).
    """

    kt_initial: float = 0.16  # aa §6.7 default kt; aa §7.1 quad MPC "default thrust gain 0.16"
    kt_min: float = 0.1  # aa §6.7 kt_min
    kt_max: float = 0.25  # aa §6.7 kt_max
    mixing_gain: float = 0.1  # aa §6.7 "mixing 0.1" (lambda of eq. 12)
    delay_ticks: int = 1  # aa §6.7 buffer_size 1 (Matrice and simulator: 10, aa §7.2)
    # The mixing gain used while a payload is picked up so kt adapts fast: aa §7.1
    # PickPlaceStateMachineConfig object_pickup_thrust_gain default 0.1 (deployed 0.4, aa §7.2).
    pickup_mixing_gain: float = 0.1
    # aa §6.7 divides by max(u0, 0.01). Mine: below this command the sample is skipped instead,
    # because with the motors idle (landed) the ratio says nothing about kt.
    min_thrust_cmd: float = 0.01

    def __post_init__(self) -> None:
        for name in ("kt_initial", "kt_min", "kt_max", "min_thrust_cmd"):
            require_finite(name, getattr(self, name))
        if not 0.0 < self.kt_min <= self.kt_max:
            raise ValueError(f"kt range must satisfy 0 < kt_min <= kt_max, got "
                             f"kt_min={self.kt_min!r}, kt_max={self.kt_max!r}")
        if self.kt_initial < self.kt_min:
            raise ValueError(f"kt_initial {self.kt_initial!r} should be greater than or equal "
                             f"to minimum: {self.kt_min!r}")  # aa §6.7 message
        if self.kt_initial > self.kt_max:
            raise ValueError(f"kt_initial {self.kt_initial!r} should be less than or equal to "
                             f"maximum: {self.kt_max!r}")  # aa §6.7 message
        _check_mixing_gain("mixing_gain", self.mixing_gain)
        _check_mixing_gain("pickup_mixing_gain", self.pickup_mixing_gain)
        _check_delay("delay_ticks", self.delay_ticks)
        if self.min_thrust_cmd <= 0.0:
            raise ValueError(f"min_thrust_cmd must be > 0, got {self.min_thrust_cmd!r}")


@dataclass(frozen=True)
class AttitudeBiasConfig:
    """Roll/pitch bias estimator (paper eq. 13-14, aa §6.7 second bullet)."""

    mixing_gain: float = 0.1  # aa §6.7 rp_mixing 0.1
    max_bias_rad: float = 0.05  # aa §6.7 max_rp_bias 0.05 (about 2.9 deg; the paper saw 0.5 deg)
    initial_roll_bias_rad: float = 0.0  # aa §6.7 "initial biases 0"
    initial_pitch_bias_rad: float = 0.0  # aa §6.7 "initial biases 0"

    def __post_init__(self) -> None:
        # aa §6.7 rejects rp_mixing outside the open (0, 1); [0, 1] is accepted here so the
        # estimate can be frozen (0) during contact like kt, and 1 means "no filtering".
        _check_mixing_gain("mixing_gain", self.mixing_gain)
        require_finite("max_bias_rad", self.max_bias_rad)
        if self.max_bias_rad < 0.0:
            raise ValueError(f"max_bias_rad must be >= 0, got {self.max_bias_rad!r}")
        for name in ("initial_roll_bias_rad", "initial_pitch_bias_rad"):
            value = require_finite(name, getattr(self, name))
            if abs(value) > self.max_bias_rad:
                raise ValueError(f"{name} {value!r} is outside +/-max_bias_rad "
                                 f"({self.max_bias_rad!r})")


@dataclass(frozen=True)
class ContactForceConfig:
    """Contact-force (acceleration-bias) estimator (paper eq. 15, aa §6.8)."""

    mixing_gain: float = 0.1  # aa §6.8 default mixing 0.1
    delay_ticks: int = 1  # aa §6.8 default delay_buffer 1 (deployed sensor-place: 10)
    # aa §6.8's proto default max_bias is 0.05 m/s^2, which can never reach the placing
    # threshold (default -1, aa §7.1; deployed -0.3, aa §7.2), so the deployed sensor-place
    # value 3.0 (aa §6.8) is the default here.
    max_bias_m_s2: float = 3.0

    def __post_init__(self) -> None:
        _check_mixing_gain("mixing_gain", self.mixing_gain)
        _check_delay("delay_ticks", self.delay_ticks)
        require_finite("max_bias_m_s2", self.max_bias_m_s2)
        if self.max_bias_m_s2 <= 0.0:
            raise ValueError(f"max_bias_m_s2 must be > 0, got {self.max_bias_m_s2!r}")


# ----------------------------------------------------------------------------- presets

#: The Matrice pick-place deployment (aa §7.2: kt 0.18, buffer 10, mixing 0.2).
MATRICE_THRUST_GAIN = ThrustGainConfig(kt_initial=0.18, mixing_gain=0.2, delay_ticks=10,
                                       pickup_mixing_gain=0.4)  # aa §7.2 pickup gain 0.4
#: The simulator deployment (aa §7.2 simulator_config: kt 0.16, buffer 10).
SIMULATOR_THRUST_GAIN = ThrustGainConfig(kt_initial=0.16, delay_ticks=10)
#: The Matrice roll/pitch bias settings (aa §7.2: max rp bias 0.025, rp mixing 0.01, initial
#: biases (0.005, -0.015)).
MATRICE_ATTITUDE_BIAS = AttitudeBiasConfig(mixing_gain=0.01, max_bias_rad=0.025,
                                           initial_roll_bias_rad=0.005,
                                           initial_pitch_bias_rad=-0.015)
#: The deployed sensor-place settings (aa §6.8: mixing 0.01, max_bias 3.0, buffer 10).
SENSOR_PLACE_CONTACT_FORCE = ContactForceConfig(mixing_gain=0.01, delay_ticks=10,
                                                max_bias_m_s2=3.0)
