"""The last resort: what lands a vehicle that a run leaves in the air under nobody's control.

A run ends when its mission reaches a final state, at a time limit, on Ctrl-C, or after a
fault; if the vehicle is then still armed with the autopilot in SDK mode (nobody else flies
it), the runner hands it to its adapter's last resort (docs/semantics.md, S24) and keeps the
loop going until the vehicle is on the ground and disarmed or the pilot has it.

:class:`PositionLanding` is the generic one, for an adapter with a position loop
(``position_setpoint``, ``yaw_setpoint``; ``motors`` if it has them): hold where the vehicle is for
``hold_s``, then bring the setpoint down at ``descent_m_s``; once the vehicle no longer follows
it down (standing on the ground) for ``settle_s``, disarm. A real platform's adapter overrides
:meth:`~missionlang.adapters.base.Adapter.last_resort` with its autopilot's own land mode.

Imports only the standard library; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["LastResort", "LastResortStep", "PositionLanding", "under_nobodys_control"]

#: Commands the generic last resort needs from an adapter (and ``motors``, when it has them, to
#: switch the motors off on the ground; without, the adapter disarms on touching down).
POSITION_LANDING_COMMANDS = frozenset({"position_setpoint", "yaw_setpoint"})


def under_nobodys_control(signals: Mapping[str, Any]) -> bool:
    """Whether the vehicle's motors run with the autopilot taking the executive's commands
    (``autopilot.armed`` and not ``autopilot.sdk_mode`` false): the pilot's switch means the
    pilot flies it; motors off means it is not flying. A platform that reports no ``armed``
    flag counts as flying nothing."""
    return signals.get("autopilot.armed") is True and signals.get("autopilot.sdk_mode") is not False


@dataclass(frozen=True)
class LastResortStep:
    """One tick of a last resort: the commands to send, and whether it has finished (the
    vehicle down and disarmed)."""

    commands: Mapping[str, Any]
    done: bool = False


class LastResort(ABC):
    """A landing the runner drives after the mission: :meth:`begin` once, then :meth:`step`
    every tick with that tick's observation."""

    #: What the run log and summary call it.
    description: str = ""

    @abstractmethod
    def begin(self, t: float, signals: Mapping[str, Any]) -> None:
        """Take over at ``t``, the vehicle as ``signals`` report it."""

    @abstractmethod
    def step(self, t: float, signals: Mapping[str, Any]) -> LastResortStep:
        """The commands of the tick at ``t``."""


def _number(signals: Mapping[str, Any], name: str, default: float = 0.0) -> float:
    value = signals.get(name)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return default


class PositionLanding(LastResort):
    """Hold, then descend on the adapter's position loop at a safe rate, then disarm."""

    description = "hold, then land on the position loop"

    def __init__(self, *, hold_s: float = 2.0, descent_m_s: float = 0.3,
                 settle_s: float = 1.0, stalled_m: float = 0.02, disarm: bool = True) -> None:
        self.disarm = disarm
        self.hold_s, self.descent_m_s = hold_s, descent_m_s
        self.settle_s, self.stalled_m = settle_s, stalled_m
        self._t0 = 0.0
        self._hold = (0.0, 0.0, 0.0)
        self._yaw = 0.0
        self._low_z = math.inf  # the lowest height seen since the descent began
        self._low_since: float | None = None  # when that height was last lowered by stalled_m
        self._disarm_sent = False

    def begin(self, t: float, signals: Mapping[str, Any]) -> None:
        self._t0 = t
        self._hold = (_number(signals, "pose.x"), _number(signals, "pose.y"),
                      _number(signals, "pose.z"))
        self._yaw = _number(signals, "pose.yaw")
        self._low_z, self._low_since = math.inf, None
        self._disarm_sent = False

    def step(self, t: float, signals: Mapping[str, Any]) -> LastResortStep:
        if self._disarm_sent and signals.get("autopilot.armed") is not True:
            return LastResortStep({}, done=True)
        x, y, z0 = self._hold
        descending_s = t - self._t0 - self.hold_s
        if descending_s <= 0.0:
            return LastResortStep({"position_setpoint": [x, y, z0], "yaw_setpoint": self._yaw})
        setpoint_z = z0 - self.descent_m_s * descending_s
        z = _number(signals, "pose.z", z0)
        if z < self._low_z - self.stalled_m or self._low_since is None:
            self._low_z, self._low_since = min(z, self._low_z), t
        # On the ground: the setpoint has gone well below the vehicle, which no longer follows.
        grounded = setpoint_z < z - 0.2 and t - self._low_since >= self.settle_s
        commands: dict[str, Any] = {"position_setpoint": [x, y, setpoint_z],
                                    "yaw_setpoint": self._yaw}
        if (grounded or self._disarm_sent) and self.disarm:
            commands["motors"] = "disarm"
            self._disarm_sent = True
        return LastResortStep(commands)
