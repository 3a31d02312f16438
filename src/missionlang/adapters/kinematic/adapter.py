"""The ``kinematic`` adapter: the commands, the sub-step loop and the signal table.

See the package docstring (missionlang.adapters.kinematic) for the model, and
docs/adapters.md for its commands, signals and world formats.
"""

from __future__ import annotations

import bisect
import math
import random
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from missionlang.adapters.base import (
    INTERPRETER_SIGNALS,
    Adapter,
    CommandRejected,
    range_problem,
)
from missionlang.adapters.kinematic.config import (
    JOINT_MAX_RAD,
    JOINT_MIN_RAD,
    JOINT_SPEED_RAD_S,
    read_world,
)
from missionlang.adapters.kinematic.scene import Scene
from missionlang.adapters.kinematic.vehicle import (
    Arm,
    Vehicle,
    norm,
    rotation_columns,
    wrap,
)
from missionlang.control.acceleration import AttitudeResponse
from missionlang.diagnostics import suggestion_hint
from missionlang.resources import worlds_dir
from missionlang.signals import STANDARD_SIGNALS, SignalCatalogue

if TYPE_CHECKING:
    from missionlang.adapters.kinematic.perception import Perception

__all__ = ["COMMANDS", "KinematicAdapter"]

# Battery voltage of a 6S LiPo pack (the DJI Matrice 100's TB47D/TB48D class used in the paper):
# 4.2 V per cell full, 3.5 V per cell at the 0 % the autopilot reports.
_CELLS = 6
_CELL_FULL_V, _CELL_EMPTY_V = 4.2, 3.5
_COMMAND_DELAY_S = AttitudeResponse().delay_s  # the sim autopilot's 20 ms
# The contact-force estimate: the sim's estimator's filter (ContactForceConfig defaults: each
# tick moves it a tenth of the way to the sample; clamped to 3 m/s^2 times the body's mass).
_FORCE_MIXING = 0.1
_FORCE_LIMIT_M_S2 = 3.0
#: A bound on the pad's speed relative to the vehicle's (arm joints at 0.7 rad/s, the attitude
#: turning the arm) and on the vehicle's change of speed within a tick, and a margin (mine,
#: generous): within the tick's travel at that speed of nothing, no contact can happen.
_TIP_SPEED_M_S = 5.0
_NEAR_MARGIN_M = 0.02
_RPYT_KEYS = ("roll_rad", "pitch_rad", "yaw_rate_rad_s", "thrust_normalised")
_THRUST_GAIN_MODES = ("pickup", "freeze", "default")
_CLEAR = object()  # an inject() entry that ends the override

COMMANDS: frozenset[str] = frozenset({
    "rpyt",  # {roll_rad, pitch_rad, yaw_rate_rad_s, thrust_normalised}: the autopilot model
    "position_setpoint",  # [x, y, z] in m (mission frame, z up); holds until replaced
    "velocity_setpoint",  # [vx, vy, vz] in m/s; replaces a position setpoint
    "yaw_setpoint",  # rad, for the setpoint modes
    "motors",  # "arm" | "disarm"
    "arm_joint_velocity",  # [q1dot, q2dot] in rad/s, clipped to 0.7 rad/s
    "arm_cartesian",  # [x, z] in m, arm frame: the Cartesian arm controller; holds
    "arm_joints",  # [joint1, joint2] in rad: move there at a bounded rate
    "arm_power",  # true | false
    "gripper",  # "release" (and, without a sim world, "engage")
    "estimator",  # {thrust_gain: pickup|freeze|default, contact_force: reset}
})


class KinematicAdapter(Adapter):
    name = "kinematic"
    # the sim's world files, and its default world (a table, three packages and a shelf)
    reads_worlds_of = {"sim": worlds_dir() / "table_shelf.yaml"}
    summary = ("Deterministic analytic double of the sim: point vehicle with the sim's autopilot "
               "model, arm, gripper, camera, depth sensor and wall contact; setpoint modes.")

    def __init__(self, *, seed: int = 0, world: Path | None = None, rate_hz: float = 50.0,
                 events: Collection[str] = ()) -> None:
        super().__init__(seed=seed, world=world, rate_hz=rate_hz, events=events)
        self.config, self.platform, self.world_model = read_world(self.world, self.seed)
        self._noise_seed = self.seed % 2**32  # the sim's seeds for its draws
        self._catalogue = SignalCatalogue(
            spec for name, spec in STANDARD_SIGNALS.items() if name not in INTERPRETER_SIGNALS)
        self._overrides: dict[str, list[tuple[float, Any]]] = {}
        from missionlang.control.arm import ArmConfig, CartesianArmController, PlanarArm

        self._planar_arm = PlanarArm(ArmConfig(
            link_lengths_m=self.platform.link_lengths_m, joint_min_rad=JOINT_MIN_RAD,
            joint_max_rad=JOINT_MAX_RAD, max_joint_speed_rad_s=JOINT_SPEED_RAD_S))
        self._arm_controller_type = CartesianArmController
        self._perception: Perception | None = None
        self._last: tuple[float, dict[str, Any]] | None = None
        self._closed = False
        self.reset()

    # ------------------------------------------------------------------ interface
    def signals(self) -> SignalCatalogue:
        return self._catalogue

    def capabilities(self) -> frozenset[str]:
        return COMMANDS

    def observe(self, t: float) -> Mapping[str, Any]:
        repeated = self._repeat_or_check(self._last, t)
        if repeated is not None:
            return repeated
        self._advance(t)
        self._estimate()
        if self._arm_target is not None:
            self._arm_loop(t)
        values = self._values(t)
        self._last = (t, values)
        return dict(values)

    def command(self, t: float, commands: Mapping[str, Any]) -> None:
        problems: list[str] = []
        for key, value in commands.items():
            problem = self._apply(t, key, value)
            if problem:
                problems.append(problem)
            elif key == "arm_cartesian":
                self._arm_loop(t)  # the new arm target acts from this tick on
        if problems:
            raise CommandRejected(problems)

    def chance_faults(self) -> Mapping[str, int]:
        """The world's chance faults so far (the sim's names): attach attempts and failures,
        camera frames dropped, marker drop-outs, adhesion attempts and failures."""
        s, p = self.scene, self._perception
        if s is None or p is None:
            return {}
        counts = {"attach_attempts": s.attach_attempts, "attach_failures": s.attach_failures,
                  "frames_dropped": p.frames_dropped, "marker_dropouts": p.marker_dropouts}
        if s.payload is not None:
            counts["adhesion_attempts"] = s.adhesion_attempts
            counts["adhesion_failures"] = s.adhesion_failures
        return counts

    def close(self) -> None:
        self._closed = True

    # ------------------------------------------------------------------ scene read-out
    def placed_packages(self) -> dict[str, bool]:
        """Each package of the world: whether it rests on its destination slot (empty without
        a sim world)."""
        return self.scene.placed() if self.scene is not None else {}

    def task_truth(self) -> Mapping[str, Any]:
        """The double's ground truth, as the sim's: ``packages`` and ``packages_on_slots``
        with a package world, ``sensor_on_wall`` (stuck there, out of the gripper) with a
        wall."""
        s = self.scene
        if s is None:
            return {}
        truth: dict[str, Any] = {}
        if s.packages:
            placed = s.placed()
            truth["packages"], truth["packages_on_slots"] = len(placed), sum(placed.values())
        if s.payload is not None:
            truth["sensor_on_wall"] = s.bond is not None and s.held is not s.payload
        return truth

    def end_effector(self) -> tuple[float, float]:
        """The gripper's pad (the arm's tip) in the mission frame's x-z plane, m."""
        return self._tip

    # ------------------------------------------------------------------ test hooks
    def inject(self, t: float, signal: str, value: Any) -> None:
        """From time ``t`` on, publish ``value`` for ``signal`` instead of the model's value;
        ``value=None`` ends the override at ``t``. Injections may be given in any order."""
        if signal not in self._catalogue:
            raise ValueError(f"kinematic: no signal '{signal}' to inject; "
                             + suggestion_hint(signal, self._catalogue, "signals"))
        entries = self._overrides.setdefault(signal, [])
        keys = [e[0] for e in entries]
        entries.insert(bisect.bisect_right(keys, t), (float(t), _CLEAR if value is None
                                                      else value))

    def reset(self) -> None:
        """Back to the start: the vehicle, the arm, the world's bodies and the sensors as they
        were built (injections are kept)."""
        self._rng = random.Random(self.seed)
        self._t = 0.0
        self.vehicle = Vehicle(self.config, self.platform)
        self.arm = Arm(self.config, self.platform.start_joints_rad)
        self._arm_target: tuple[float, float] | None = None
        self._arm_controller = self._arm_controller_type(self._planar_arm)
        self._arm_key: tuple[float, float, tuple[float, float]] | None = None
        self._gripper = False  # the switch without a sim world
        self._kt_frozen: float | None = None
        self._force = (0.0, 0.0, 0.0)  # the tick's mean contact and drag force, N
        self._estimate_n = [0.0, 0.0, 0.0]
        self.scene: Scene | None = None
        self._tip = self._tip_now()
        if self.world_model is not None:
            self.scene = Scene(self.world_model, self._noise_seed)
            if self.world_model.wall is not None:
                self.scene.start_holding_payload(self._tip)
            self.vehicle.set_carried(self.scene.carried_kg)
            if self._perception is None:
                from missionlang.adapters.kinematic.perception import Perception

                self._perception = Perception(self.world_model, self.scene, self._noise_seed)
            else:
                self._perception.scene = self.scene
                self._perception.reset()
        self._last = None

    # ------------------------------------------------------------------ model
    def _advance(self, t: float) -> None:
        span = t - self._t
        if span <= 0:
            return
        veh, arm, scene = self.vehicle, self.arm, self.scene
        physics = veh.mode == "rpyt"
        bound = self.config.physics_step_s if physics else self.config.max_step_s
        steps = max(1, math.ceil(span / bound - 1e-9))
        h = span / steps
        sx = sy = sz = 0.0
        tip = self._tip
        # Far from every surface, body and plate for this whole span (a bound on how fast the
        # pad can move: the vehicle's speed plus _TIP_SPEED_M_S), no contact or switch check
        # can find anything: skip them, as the sim skips its gripper checks.
        near = scene is not None and scene.near(
            tip, (norm(veh.v) + _TIP_SPEED_M_S) * span + _NEAR_MARGIN_M)
        done = 0
        for k in range(steps):
            if veh.at_rest() and arm.at_rest():  # nothing moves until the next command
                veh.rest()
                break
            fx = fy = fz = 0.0
            if physics:
                fx, fy, fz = veh.drag_force()
                if near:
                    assert scene is not None
                    cx, cz = scene.forces(tip, veh.v[0], veh.v[2])
                    fx += cx
                    fz += cz
                sx += fx * h
                sy += fy * h
                sz += fz * h
            veh.step(self._t + k * h, h, (fx, fy, fz))
            arm.step(h)
            done += 1
            if near:
                assert scene is not None
                tip = self._tip_now()
                scene.update(tip, h)
                veh.set_carried(scene.carried_kg)
        if scene is not None:
            if not near:
                tip = self._tip_now()
                scene.far(tip, done * h)
            scene.idle((steps - done) * h)
        self._tip = tip if near else self._tip_now()
        self._force = (sx / span, sy / span, sz / span)
        self._t = t

    def _tip_now(self) -> tuple[float, float]:
        """The pad (the end of the arm) in the x-z plane: the shoulder's mount, the links at
        the joint angles (q1 from straight down, towards the nose positive), the attitude."""
        v, pl = self.vehicle, self.platform
        q1, q2 = self.arm.q
        l1, l2 = pl.link_lengths_m
        forward = pl.mount_m[0] + l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
        up = pl.mount_m[1] - l1 * math.cos(q1) - l2 * math.cos(q1 + q2)
        ex, ez = rotation_columns(v.roll, v.pitch, v.yaw)
        return (v.p[0] + forward * ex[0] + up * ez[0], v.p[2] + forward * ex[2] + up * ez[2])

    def _estimate(self) -> None:
        """The contact-force estimate: the tick's mean external force (contacts, drag),
        filtered and clamped as the sim's estimator filters its samples."""
        limit = _FORCE_LIMIT_M_S2 * self.vehicle.body_mass
        est = self._estimate_n
        for i in range(3):
            value = est[i] + _FORCE_MIXING * (self._force[i] - est[i])
            est[i] = -limit if value < -limit else limit if value > limit else value

    def _arm_loop(self, t: float) -> None:
        """The Cartesian arm controller at the mission rate, towards ``arm_cartesian``. Its
        law is memoryless: the same joints and target give the same command, so a held arm
        (its joints unchanged since the last tick) keeps the last one."""
        assert self._arm_target is not None
        key = (self.arm.q[0], self.arm.q[1], self._arm_target)
        if key == self._arm_key:
            return
        cmd = self._arm_controller.update(t, self.arm.q, self._arm_target)
        self.arm.set_velocity(cmd.joint_velocity_rad_s.tolist())
        self._arm_key = key

    def _values(self, t: float) -> dict[str, Any]:
        c, veh = self.config, self.vehicle
        x, y, z = veh.p
        vx, vy, vz = veh.v
        yaw = veh.yaw
        if c.noise_position_m > 0:
            x, y, z = (x + self._rng.gauss(0.0, c.noise_position_m),
                       y + self._rng.gauss(0.0, c.noise_position_m),
                       max(0.0, z + self._rng.gauss(0.0, c.noise_position_m)))
        if c.noise_velocity_m_s > 0:
            vx, vy, vz = (vx + self._rng.gauss(0.0, c.noise_velocity_m_s),
                          vy + self._rng.gauss(0.0, c.noise_velocity_m_s),
                          vz + self._rng.gauss(0.0, c.noise_velocity_m_s))
        if c.noise_yaw_rad > 0:
            yaw = wrap(yaw + self._rng.gauss(0.0, c.noise_yaw_rad))
        percent = max(0.0, c.battery_start_percent - c.battery_drain_percent_s * t)
        cell = _CELL_EMPTY_V + (_CELL_FULL_V - _CELL_EMPTY_V) * min(percent, 100.0) / 100.0
        tracking = (norm([veh.target[i] - veh.p[i] for i in range(3)])
                    if veh.mode == "position" else 0.0)
        attitude = (veh.roll, veh.pitch, veh.yaw)
        if self._perception is not None and self.scene is not None:
            detections = self._perception.detections(t, veh.p, attitude)
            visible = len(detections)
            points = self._perception.depth_points(t, veh.p, attitude)
            engaged = self.scene.switch
        else:
            detections, points = (), ()
            visible = int(c.markers_visible)
            engaged = self._gripper
        fx, fy, fz = self._estimate_n
        values: dict[str, Any] = {
            "battery.percent": percent,
            "battery.voltage": _CELLS * cell,
            "autopilot.sdk_mode": True,
            "autopilot.armed": veh.published_armed(),
            "pose.x": x, "pose.y": y, "pose.z": z,
            "pose.roll": veh.roll, "pose.pitch": veh.pitch, "pose.yaw": yaw,
            "velocity.x": vx, "velocity.y": vy, "velocity.z": vz,
            "speed": math.sqrt(vx * vx + vy * vy + vz * vz),
            "arm.powered": self.arm.powered,
            "arm.joint1": self.arm.q[0], "arm.joint2": self.arm.q[1],
            "gripper.engaged": engaged,
            "camera.markers_visible": visible,
            "camera.detections": detections,
            "depth.points": points,
            "estimator.thrust_gain": (self._kt_frozen if self._kt_frozen is not None
                                      else veh.thrust_gain),
            "estimator.contact_force.x": fx,
            "estimator.contact_force.y": fy,
            "estimator.contact_force.z": fz,
            "estimator.contact_force": math.sqrt(fx * fx + fy * fy + fz * fz),
            "estimator.external_acceleration.x": fx / veh.body_mass,
            "estimator.external_acceleration.y": fy / veh.body_mass,
            "estimator.external_acceleration.z": fz / veh.body_mass,
            "tracking.error": tracking,
        }
        for name, entries in self._overrides.items():
            i = bisect.bisect_right([e[0] for e in entries], t + 1e-12)
            if i and entries[i - 1][1] is not _CLEAR:
                values[name] = entries[i - 1][1]
        return values

    # ------------------------------------------------------------------ commands
    def _apply(self, t: float, key: str, value: Any) -> str | None:
        out_of_range = range_problem(key, value)
        if out_of_range is not None:
            return out_of_range
        veh = self.vehicle
        if key == "position_setpoint":
            vec = _vector(value, 3)
            if vec is None:
                return f"position_setpoint must be [x, y, z] in m, got {value!r}"
            veh.to_setpoints("position")
            veh.target = vec
        elif key == "velocity_setpoint":
            vec = _vector(value, 3)
            if vec is None:
                return f"velocity_setpoint must be [vx, vy, vz] in m/s, got {value!r}"
            veh.to_setpoints("velocity")
            veh.v_target = vec
        elif key == "yaw_setpoint":
            if not _finite(value):
                return f"yaw_setpoint must be a number in rad, got {value!r}"
            veh.yaw_target = wrap(float(value))
        elif key == "rpyt":
            if not isinstance(value, Mapping) or set(value) != set(_RPYT_KEYS) \
                    or not all(_finite(value[k]) for k in _RPYT_KEYS):
                return ("rpyt must be a mapping of finite numbers with the keys "
                        + ", ".join(_RPYT_KEYS) + f", got {value!r}")
            veh.to_rpyt()
            veh.send(t + _COMMAND_DELAY_S, *(float(value[k]) for k in _RPYT_KEYS))
        elif key == "motors":
            if value not in ("arm", "disarm"):
                return f"motors must be \"arm\" or \"disarm\", got {value!r}"
            veh.to_rpyt()
            veh.armed = value == "arm"
        elif key in ("arm_joint_velocity", "arm_cartesian", "arm_joints"):
            return self._arm_command(key, value)
        elif key == "arm_power":
            if not isinstance(value, bool):
                return f"arm_power must be true or false, got {value!r}"
            self.arm.powered = value
        elif key == "gripper":
            return self._gripper_command(value)
        elif key == "estimator":
            return self._estimator_command(value)
        else:
            return (f"the kinematic adapter has no command '{key}'; "
                    + suggestion_hint(key, COMMANDS, "commands"))
        return None

    def _arm_command(self, key: str, value: Any) -> str | None:
        vec = _vector(value, 2)
        self._arm_key = None  # the next arm loop computes afresh
        if key == "arm_joint_velocity":
            if vec is None:
                return f"arm_joint_velocity must be [q1dot, q2dot] in rad/s, got {value!r}"
            self._arm_target = None
            self.arm.set_velocity(vec)
        elif key == "arm_cartesian":
            if vec is None:
                return f"arm_cartesian must be [x, z] in m (arm frame), got {value!r}"
            self._arm_target = (vec[0], vec[1])
        else:
            if vec is None:
                return f"arm_joints must be [joint1, joint2] in rad, got {value!r}"
            self._arm_target = None
            self.arm.set_targets(vec)
        return None

    def _gripper_command(self, value: Any) -> str | None:
        if self.scene is None:  # no world to grip: the switch follows the command
            if value not in ("engage", "release"):
                return f"gripper must be 'engage' or 'release', got {value!r}"
            self._gripper = value == "engage"
            return None
        if value != "release":
            return (f"gripper must be \"release\" in a sim world, got {value!r} (the magnet "
                    "attaches by itself when the pad lands on a plate, as in the sim)")
        self.scene.release()
        self.vehicle.set_carried(self.scene.carried_kg)
        return None

    def _estimator_command(self, value: Any) -> str | None:
        """The thrust-gain estimate held (freeze) or following the true gain again
        (pickup, default); the contact-force estimate reset to zero."""
        if not isinstance(value, Mapping) or not value or \
                not set(value) <= {"thrust_gain", "contact_force"}:
            return ("estimator must be a mapping of thrust_gain and/or contact_force, got "
                    f"{value!r}")
        mode = value.get("thrust_gain")
        if mode is not None and mode not in _THRUST_GAIN_MODES:
            return f"estimator thrust_gain must be pickup, freeze or default, got {mode!r}"
        if value.get("contact_force", "reset") != "reset":
            return f"estimator contact_force must be reset, got {value['contact_force']!r}"
        if mode == "freeze":
            if self._kt_frozen is None:
                self._kt_frozen = self.vehicle.thrust_gain
        elif mode is not None:
            self._kt_frozen = None
        if "contact_force" in value:
            self._estimate_n = [0.0, 0.0, 0.0]
        return None


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def _vector(value: Any, n: int) -> list[float] | None:
    if hasattr(value, "tolist"):  # numpy arrays, without importing numpy
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != n \
            or not all(_finite(v) for v in value):
        return None
    return [float(v) for v in value]
