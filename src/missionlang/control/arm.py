"""Kinematics and a Cartesian end-effector controller for the 2-DoF planar arm (paper V-B).

Owns :class:`PlanarArm` (forward and inverse kinematics with an elbow choice, the Jacobian,
reachability and joint limits), :class:`CartesianArmController` (a proportional law in Cartesian
space mapped to joint velocities through a damped least-squares inverse Jacobian, within joint
and joint-speed limits), their config dataclasses and :class:`UnreachableTargetError`.

Frames and angles: the arm's own plane, origin at the shoulder joint, x along link 1 when
q1 = 0, y 90 deg counterclockwise from x; q1 is link 1's angle from x, q2 is link 2's angle
from link 1, both counterclockwise positive. ``p = (l1 c1 + l2 c12, l1 s1 + l2 s12)``.
*Elbow up* means q2 < 0: the elbow lies counterclockwise of the shoulder-to-hand line (above it
for a target straight ahead). Where the arm's plane sits on the vehicle (the original's
``arm_transform``) is the caller's business: this module only knows the plane. The paper treats
the arm as a kinematic system controlled independently of the vehicle (section III-A), which is
what this module assumes too.

Numbers cite ``aa §x`` (../shared/reference/aerial_autonomy.md); "mine" marks a choice made here.

Imports numpy only; must not import the other control modules, the estimation package, the
interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "ArmConfig",
    "ArmControllerConfig",
    "ArmCommand",
    "CartesianArmController",
    "PlanarArm",
    "UnreachableTargetError",
]

Vec = npt.NDArray[np.float64]

# A target this close to the edge of the workspace (relative to the reach) still counts as on
# it: round-off in x^2 + y^2 must not turn a point on the boundary into "unreachable".
_REACH_RTOL = 1e-12

_isfinite = math.isfinite  # looked up once: the controller's every call uses them
_sqrt = math.sqrt


def _vector2(name: str, value: Any) -> Vec:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 2-vector of numbers, got {value!r}") from None
    if array.shape != (2,):
        raise ValueError(f"{name} must have shape (2,), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


_FLOAT64 = np.dtype(np.float64)


def _pair(name: str, value: Any) -> tuple[float, float]:
    """:func:`_vector2` as two Python floats: the same checks and messages, without building an
    array for the common inputs (a float64 array of shape (2,), a tuple or list of two floats).

    The arm's math runs on Python floats: on 2-vectors numpy's per-call overhead is most of the
    time.
    """
    kind = type(value)
    if kind is np.ndarray and value.dtype is _FLOAT64 and value.shape == (2,):
        x, y = value.tolist()
    elif (kind is tuple or kind is list) and len(value) == 2 \
            and type(value[0]) is float and type(value[1]) is float:
        x, y = value
    else:
        x, y = _vector2(name, value).tolist()
        return x, y
    if _isfinite(x) and _isfinite(y):
        return x, y
    raise ValueError(f"{name} must be finite, got {[x, y]}")


def _positive(name: str, value: float) -> None:
    if isinstance(value, bool) or not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` on floats: min(max(x, low), high), a tie going to the bound, NaN x kept."""
    x = low if low >= x else x
    return high if high <= x else x


def _wrap_rad(angle: float) -> float:
    """Angle in (-pi, pi]."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


class UnreachableTargetError(ValueError):
    """An inverse-kinematics target outside the annulus the arm can reach."""

    def __init__(self, target_m: Vec, distance_m: float, min_reach_m: float,
                 max_reach_m: float) -> None:
        self.target_m = target_m
        self.distance_m = distance_m
        self.min_reach_m = min_reach_m
        self.max_reach_m = max_reach_m
        super().__init__(
            f"target {target_m.tolist()} m is {distance_m:.6g} m from the shoulder; the arm "
            f"reaches from {min_reach_m:.6g} m to {max_reach_m:.6g} m")


@dataclass(frozen=True)
class ArmConfig:
    """Geometry and limits of the arm."""

    link_lengths_m: tuple[float, float] = (0.255, 0.296)  # aa §7.2 SimpleArm link lengths
    # Mine: the original lists no joint ranges. The shoulder may turn half a turn either way;
    # the elbow stops 0.05 rad short of folding link 2 back onto link 1.
    joint_min_rad: tuple[float, float] = (-math.pi, -(math.pi - 0.05))
    joint_max_rad: tuple[float, float] = (math.pi, math.pi - 0.05)
    # aa §7.1 Airm MPC "max joint velocity 0.7" (and the deployed joint bounds +/-0.7, aa §7.2)
    max_joint_speed_rad_s: tuple[float, float] = (0.7, 0.7)

    def __post_init__(self) -> None:
        for name in ("link_lengths_m", "joint_min_rad", "joint_max_rad",
                     "max_joint_speed_rad_s"):
            value = getattr(self, name)
            if len(value) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                          and math.isfinite(v) for v in value):
                raise ValueError(f"{name} must be two finite numbers, got {value!r}")
        for i in range(2):
            _positive(f"link_lengths_m[{i}]", self.link_lengths_m[i])
            _positive(f"max_joint_speed_rad_s[{i}]", self.max_joint_speed_rad_s[i])
            if not self.joint_min_rad[i] < self.joint_max_rad[i]:
                raise ValueError(f"joint {i + 1}: joint_min_rad {self.joint_min_rad[i]!r} must "
                                 f"be below joint_max_rad {self.joint_max_rad[i]!r}")


class PlanarArm:
    """Two revolute joints in a plane (see the module docstring for frames and signs)."""

    def __init__(self, config: ArmConfig | None = None) -> None:
        self.config = config if config is not None else ArmConfig()
        self.l1_m, self.l2_m = (float(v) for v in self.config.link_lengths_m)
        self.joint_min_rad = np.array(self.config.joint_min_rad, dtype=np.float64)
        self.joint_max_rad = np.array(self.config.joint_max_rad, dtype=np.float64)
        self.max_joint_speed_rad_s = np.array(self.config.max_joint_speed_rad_s,
                                              dtype=np.float64)

    @property
    def min_reach_m(self) -> float:
        return abs(self.l1_m - self.l2_m)

    @property
    def max_reach_m(self) -> float:
        return self.l1_m + self.l2_m

    def forward(self, joint_angles_rad: Any) -> Vec:
        """End-effector position (m) for joint angles (rad)."""
        q1, q2 = _pair("joint_angles_rad", joint_angles_rad)
        return np.array([self.l1_m * math.cos(q1) + self.l2_m * math.cos(q1 + q2),
                         self.l1_m * math.sin(q1) + self.l2_m * math.sin(q1 + q2)])

    def elbow(self, joint_angles_rad: Any) -> Vec:
        """Elbow-joint position (m)."""
        q1 = _pair("joint_angles_rad", joint_angles_rad)[0]
        return np.array([self.l1_m * math.cos(q1), self.l1_m * math.sin(q1)])

    def jacobian(self, joint_angles_rad: Any) -> npt.NDArray[np.float64]:
        """d(position)/d(joint angles), 2 x 2 (m/rad). Singular at q2 = 0 and q2 = pi."""
        q1, q2 = _pair("joint_angles_rad", joint_angles_rad)
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        return np.array([[-self.l1_m * s1 - self.l2_m * s12, -self.l2_m * s12],
                         [self.l1_m * c1 + self.l2_m * c12, self.l2_m * c12]])

    def manipulability(self, joint_angles_rad: Any) -> float:
        """|det J| = l1 l2 |sin q2| (m^2): zero when stretched or folded."""
        q2 = _pair("joint_angles_rad", joint_angles_rad)[1]
        return self.l1_m * self.l2_m * abs(math.sin(q2))

    def is_reachable(self, position_m: Any) -> bool:
        x, y = _pair("position_m", position_m)
        return self._reachable(_sqrt(x * x + y * y))

    def _reachable(self, distance: float) -> bool:
        """Whether a point ``distance`` m from the shoulder is inside the annulus (with the
        round-off slack of ``_REACH_RTOL``)."""
        l1, l2 = self.l1_m, self.l2_m
        slack = _REACH_RTOL * (l1 + l2)
        return abs(l1 - l2) - slack <= distance <= l1 + l2 + slack

    def within_limits(self, joint_angles_rad: Any) -> bool:
        q1, q2 = _pair("joint_angles_rad", joint_angles_rad)
        (low1, low2), (high1, high2) = self.joint_min_rad.tolist(), self.joint_max_rad.tolist()
        return low1 <= q1 <= high1 and low2 <= q2 <= high2

    def inverse(self, position_m: Any, elbow_up: bool = True) -> Vec:
        """Joint angles (rad, each in (-pi, pi]) that put the end effector at ``position_m``.

        ``elbow_up`` picks q2 <= 0, otherwise q2 >= 0. Raises :class:`UnreachableTargetError`
        outside the reachable annulus. Joint limits are not applied here: check the answer with
        :meth:`within_limits`.
        """
        x, y = _pair("position_m", position_m)
        distance = _sqrt(x * x + y * y)
        if not self._reachable(distance):
            raise UnreachableTargetError(np.array([x, y]), distance, self.min_reach_m,
                                         self.max_reach_m)
        l1, l2 = self.l1_m, self.l2_m
        cos_q2 = (distance ** 2 - l1 ** 2 - l2 ** 2) / (2.0 * l1 * l2)
        q2 = math.acos(max(-1.0, min(1.0, cos_q2)))  # law of cosines; clip the round-off
        if elbow_up:
            q2 = -q2
        q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        return np.array([_wrap_rad(q1), _wrap_rad(q2)])

    def closest_reachable(self, position_m: Any, margin_m: float = 0.0) -> Vec:
        """The point of the annulus [min_reach + margin, max_reach - margin] nearest to
        ``position_m`` (itself if inside). At the shoulder itself the direction is +x."""
        x, y = _pair("position_m", position_m)
        return np.array(self._closest(x, y, _sqrt(x * x + y * y), margin_m))

    def _closest(self, x: float, y: float, distance: float, margin_m: float
                 ) -> tuple[float, float]:
        """:meth:`closest_reachable` on floats, given ``distance`` = |(x, y)|."""
        l1, l2 = self.l1_m, self.l2_m
        max_reach = l1 + l2
        low = min(abs(l1 - l2) + margin_m, max_reach)
        high = max(max_reach - margin_m, low)
        clipped = min(max(distance, low), high)
        if clipped == distance:
            return x, y
        if distance > 0.0:
            return x / distance * clipped, y / distance * clipped
        return clipped, 0.0 * clipped  # the direction (1, 0)


@dataclass(frozen=True)
class ArmControllerConfig:
    """Gains and limits of :class:`CartesianArmController` (the original arm ran its own pose
    controller on the arm's board, aa §6.5, so most numbers here are mine)."""

    # Mine: 0.5 s time constant, ten times the 50 ms arm timer of the Matrice (aa §7.2).
    gain_per_s: float = 2.0
    # Mine: caps the Cartesian speed so that, far from singularities, the P law rather than
    # the joint-speed limit shapes the motion (0.3 m/s / 0.55 m reach < 0.7 rad/s).
    max_speed_m_s: float = 0.3
    tolerance_m: float = 0.02  # aa §7.2 arm pose tolerance 0.02
    # Damped least squares (mine): damping grows from 0 to damping_m as |sin q2| falls below
    # singular_sin (10 deg from stretched or folded), the variable damping of Nakamura and
    # Hanafusa / Chiaverini, so the inverse stays exact away from the singularities.
    damping_m: float = 0.03
    singular_sin: float = math.sin(math.radians(10.0))
    # Mine: a joint may approach its limit at most limit_gain * distance-to-limit (rad/s).
    # With Euler steps dt <= 1 / limit_gain (0.1 s here; the arm timer is 20-50 ms, aa §7.1,
    # §7.2) the angles cannot cross a limit.
    limit_gain_per_s: float = 10.0
    # Mine: at a singularity the radial direction is blocked (both Jacobian columns are
    # tangential); the elbow is turned at up to this speed to get out of it.
    escape_speed_rad_s: float = 0.3
    # Which way to bend out of the stretched pose when q2 is exactly 0.
    elbow_up: bool = True
    # Mine: unreachable targets are replaced by the nearest point this far inside the edge.
    workspace_margin_m: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("gain_per_s", "max_speed_m_s", "tolerance_m", "limit_gain_per_s",
                     "escape_speed_rad_s", "singular_sin"):
            _positive(name, getattr(self, name))
        for name in ("damping_m", "workspace_margin_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.singular_sin >= 1.0:
            raise ValueError(f"singular_sin must be below 1, got {self.singular_sin!r}")


@dataclass(frozen=True)
class ArmCommand:
    """One controller output."""

    joint_velocity_rad_s: Vec  # the command, within the speed and joint limits
    position_m: Vec  # current end-effector position
    target_m: Vec  # the point aimed at: the target, or its nearest reachable point
    error_m: float  # distance from the current position to the requested target
    converged: bool  # error_m <= tolerance_m
    target_reachable: bool
    limited: bool  # a joint-speed or joint-range limit changed the command


class CartesianArmController:
    """v = K (target - p), saturated; qdot = J^T (J J^T + lambda^2 I)^-1 v; then limits.

    Time is explicit (:meth:`update` takes ``t_s`` and checks it only moves forward); the law is
    memoryless, so nothing needs resetting between goals, only when a run's clock restarts.
    """

    def __init__(self, arm: PlanarArm | None = None,
                 config: ArmControllerConfig | None = None) -> None:
        self.arm = arm if arm is not None else PlanarArm()
        self.config = config if config is not None else ArmControllerConfig()
        self._last_t_s: float | None = None

    def reset(self) -> None:
        """Forget the time history (for a new run whose clock starts again)."""
        self._last_t_s = None

    def update(self, t_s: float, joint_angles_rad: Any, target_m: Any) -> ArmCommand:
        # The 2-DoF math is written out on Python floats (numpy's overhead per call is most of
        # the time on 2-vectors); tests/test_arm.py checks it against the matrix formulation of
        # the class docstring, which the comments below quote.
        if isinstance(t_s, bool) or not math.isfinite(t_s):
            raise ValueError(f"t_s must be finite, got {t_s!r}")
        if self._last_t_s is not None and t_s < self._last_t_s:
            raise ValueError(f"time went backwards: t_s={t_s!r} after {self._last_t_s!r}")
        q1, q2 = _pair("joint_angles_rad", joint_angles_rad)
        tx, ty = _pair("target_m", target_m)
        self._last_t_s = float(t_s)
        cfg, arm = self.config, self.arm
        l1, l2 = arm.l1_m, arm.l2_m

        # p = forward(q), and J = jacobian(q) from the same sines and cosines
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        px = l1 * c1 + l2 * c12
        py = l1 * s1 + l2 * s12
        j11, j12 = -l1 * s1 - l2 * s12, -l2 * s12
        j21, j22 = px, l2 * c12  # J[1, 0] = l1 c1 + l2 c12 is px

        distance = _sqrt(tx * tx + ty * ty)
        reachable = arm._reachable(distance)
        aim_x, aim_y = arm._closest(tx, ty, distance, cfg.workspace_margin_m)
        ex, ey = aim_x - px, aim_y - py  # error = aim - p
        vx, vy = cfg.gain_per_s * ex, cfg.gain_per_s * ey  # v = K error, saturated
        speed = _sqrt(vx * vx + vy * vy)
        if speed > cfg.max_speed_m_s:
            scale = cfg.max_speed_m_s / speed
            vx *= scale
            vy *= scale

        sin_q2 = math.sin(q2)
        closeness = max(0.0, 1.0 - abs(sin_q2) / cfg.singular_sin)  # 0 away, 1 at singular
        damping_sq = (cfg.damping_m ** 2) * (1.0 - (1.0 - closeness) ** 2)
        # qdot = J^T solve(A, v), A = J J^T + damping^2 I (symmetric): Gaussian elimination
        # with partial pivoting in the order of LAPACK's gesv (numpy's BLAS fuses some
        # multiply-adds, so the last bit may differ), LinAlgError on an exact zero pivot
        a11 = j11 * j11 + j12 * j12 + damping_sq
        a12 = j11 * j21 + j12 * j22
        a22 = j21 * j21 + j22 * j22 + damping_sq
        if abs(a12) > abs(a11):  # the pivot row [pivot, upper | rhs], then [sub, lower | rhs]
            pivot, upper, rhs_pivot, sub, lower, rhs_other = a12, a22, vy, a11, a12, vx
        else:
            pivot, upper, rhs_pivot, sub, lower, rhs_other = a11, a12, vx, a12, a22, vy
        if pivot == 0.0:
            raise np.linalg.LinAlgError("Singular matrix")
        factor = sub * (1.0 / pivot)
        last = lower - factor * upper
        if last == 0.0:
            raise np.linalg.LinAlgError("Singular matrix")
        y2 = (rhs_other - factor * rhs_pivot) / last
        y1 = (rhs_pivot - upper * y2) / pivot
        qdot1 = j11 * y1 + j21 * y2
        qdot2 = j12 * y1 + j22 * y2
        if closeness > 0.0:
            qdot2 += self._escape(q2, sin_q2, px, py, ex, ey, closeness)

        limited = False
        vmax1, vmax2 = arm.max_joint_speed_rad_s.tolist()
        ratio1, ratio2 = abs(qdot1) / vmax1, abs(qdot2) / vmax2
        ratio = ratio1 if ratio1 > ratio2 or ratio1 != ratio1 else ratio2  # np.max's NaN
        if ratio > 1.0:  # uniform scaling keeps the Cartesian direction
            qdot1 /= ratio
            qdot2 /= ratio
            limited = True
        high1, high2 = arm.joint_max_rad.tolist()
        low1, low2 = arm.joint_min_rad.tolist()
        gain = cfg.limit_gain_per_s
        # np.clip(x, lo, hi) = min(max(x, lo), hi), ties to the bound, NaN x kept
        bound_hi1 = _clip(gain * (high1 - q1), -vmax1, vmax1)
        bound_hi2 = _clip(gain * (high2 - q2), -vmax2, vmax2)
        bound_lo1 = _clip(gain * (low1 - q1), -vmax1, vmax1)
        bound_lo2 = _clip(gain * (low2 - q2), -vmax2, vmax2)
        bounded1 = _clip(qdot1, bound_lo1, bound_hi1)
        bounded2 = _clip(qdot2, bound_lo2, bound_hi2)
        limited = limited or bounded1 != qdot1 or bounded2 != qdot2

        dx, dy = tx - px, ty - py
        error_m = _sqrt(dx * dx + dy * dy)
        return ArmCommand(joint_velocity_rad_s=np.array([bounded1, bounded2]),
                          position_m=np.array([px, py]), target_m=np.array([aim_x, aim_y]),
                          error_m=error_m, converged=error_m <= cfg.tolerance_m,
                          target_reachable=reachable, limited=limited)

    def _escape(self, q2: float, sin_q2: float, px: float, py: float, ex: float, ey: float,
                closeness: float) -> float:
        """Elbow speed that unblocks the radial direction at a singularity, or 0 (for the elbow
        angle ``q2``, its sine, the position and the error).

        Stretched (cos q2 > 0), a target nearer the shoulder needs |q2| to grow; folded
        (cos q2 < 0), a farther target needs |q2| to shrink. The other two cases are already
        at the edge of the workspace and need nothing.
        """
        distance = _sqrt(px * px + py * py)
        if distance == 0.0:
            return 0.0
        radial_error = (ex * px + ey * py) / distance
        cos_q2 = math.cos(q2)
        blocked = (cos_q2 > 0.0 and radial_error < 0.0) or (cos_q2 < 0.0 and radial_error > 0.0)
        if not blocked:
            return 0.0
        if abs(sin_q2) > 1e-9:
            side = math.copysign(1.0, sin_q2)
        else:
            side = -1.0 if self.config.elbow_up else 1.0
        # fade out near the target so the nudge does not dither around it
        fade = min(1.0, abs(radial_error) / self.config.tolerance_m)
        return side * math.copysign(1.0, cos_q2) * self.config.escape_speed_rad_s * closeness * fade
