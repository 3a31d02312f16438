"""The kinematic adapter's numbers and its two world formats.

Owns :class:`KinematicConfig` (every number of the model, SI), the kinematic world format
(sections ``start``, ``limits``, ``battery``, ``noise``, ``camera``, ``integration``,
``vehicle``; :func:`load_world`), :class:`Platform` (the physical settings the model runs on:
masses, thrust gain, ground height, arm geometry, wind) and :func:`read_world`, which takes
either format: a file whose top level has ``world: 1`` is a sim world
(:func:`missionlang.sim.world.load_world`, drawn from the adapter's seed), anything else a
kinematic world.

The sim's geometry constants that a sim world implies (the landing gear's height, the arm's
start poses and limits) are repeated here, because the sim adapter's module imports pymunk;
tests/test_kinematic_missions.py checks that they equal the sim's. Imports the standard library
and missionlang's loader, units and world reader; no numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from missionlang.adapters.base import AdapterError
from missionlang.diagnostics import suggestion_hint
from missionlang.units import Dim, UnitError, convert

if TYPE_CHECKING:
    from missionlang.sim.world import World

__all__ = ["ARM_FOLDED_RAD", "ARM_FORWARD_RAD", "ARM_START_RAD", "GRAVITY_M_S2",
           "JOINT_MAX_RAD", "JOINT_MIN_RAD", "JOINT_SPEED_RAD_S", "KinematicConfig",
           "LANDED_HEIGHT_M", "Platform", "load_world", "read_world"]

#: Gravity of the rpyt model: the sim's and the control layer's (9.81 m/s^2).
GRAVITY_M_S2 = 9.81
#: The sim's landing gear (missionlang.adapters.sim.LANDED_HEIGHT_M): a landed vehicle's centre
#: rests this high, so in a sim world the ground stops the body centre here.
LANDED_HEIGHT_M = 0.31
#: The sim's arm poses (missionlang.adapters.sim): hanging down (an airborne start), folded (a
#: landed start), stretched forward holding the sensor payload (a world with a wall).
ARM_START_RAD = (0.0, 0.0)
ARM_FOLDED_RAD = (math.pi / 2, -(math.pi - 0.05))
ARM_FORWARD_RAD = (math.pi / 2, 0.0)
#: The sim's arm limits (missionlang.sim.arm_body.ArmBodyConfig).
JOINT_MIN_RAD = (-math.pi, -(math.pi - 0.05))
JOINT_MAX_RAD = (math.pi, math.pi - 0.05)
JOINT_SPEED_RAD_S = (0.7, 0.7)
#: The sim's rotor drag (missionlang.sim.wind.WindConfig.linear_drag_kg_s), N per m/s.
LINEAR_DRAG_KG_S = 0.3


@dataclass(frozen=True)
class KinematicConfig:
    """Every number of the model, in SI units. A kinematic world file overrides any of them."""

    start_x_m: float = 0.0
    start_y_m: float = 0.0
    start_z_m: float = 0.0
    start_yaw_rad: float = 0.0
    # A loaded DJI M100-class multirotor flies indoors at 1-2 m/s with gentle accelerations.
    max_speed_m_s: float = 2.0
    max_accel_m_s2: float = 2.0
    max_yaw_rate_rad_s: float = math.radians(60.0)
    position_gain_1_s: float = 1.5  # desired speed per metre of position error
    min_approach_speed_m_s: float = 0.05
    yaw_gain_1_s: float = 2.0
    arm_joint_rate_rad_s: float = 1.0  # the arm_joints command's joint speed
    # About 20 minutes of flight on a full pack, as the paper's platform with its arm.
    battery_start_percent: float = 100.0
    battery_drain_percent_s: float = 100.0 / 1200.0
    markers_visible: int = 1  # without a sim world: the markers "in view" (no detections)
    noise_position_m: float = 0.0  # standard deviations; 0 turns the noise off
    noise_velocity_m_s: float = 0.0
    noise_yaw_rad: float = 0.0
    max_step_s: float = 0.01  # integration sub-step bound of the setpoint modes
    physics_step_s: float = 0.005  # integration sub-step bound of the rpyt model
    # The rpyt model's vehicle (the sim worlds' 3.2 kg, without the arm) and its thrust gain
    # (m/s^2 per unit of normalised command: aa §7.2's 0.18, the sim's nominal kt).
    vehicle_mass_kg: float = 3.2
    thrust_gain_m_s2: float = 0.18


# World-file keys: (config field, dimension of the value).
_M, _MS, _MS2 = Dim(m=1), Dim(m=1, s=-1), Dim(m=1, s=-2)
_RAD, _RADS, _PCT, _PCTS = Dim(rad=1), Dim(rad=1, s=-1), Dim(pct=1), Dim(pct=1, s=-1)
_S, _HZ, _ONE, _KG = Dim(s=1), Dim(s=-1), Dim(), Dim(kg=1)
_WORLD_KEYS: dict[str, dict[str, tuple[str, Dim]]] = {
    "start": {"x": ("start_x_m", _M), "y": ("start_y_m", _M), "z": ("start_z_m", _M),
              "yaw": ("start_yaw_rad", _RAD)},
    "limits": {"max_speed": ("max_speed_m_s", _MS), "max_accel": ("max_accel_m_s2", _MS2),
               "max_yaw_rate": ("max_yaw_rate_rad_s", _RADS),
               "position_gain": ("position_gain_1_s", _HZ), "yaw_gain": ("yaw_gain_1_s", _HZ),
               "min_approach_speed": ("min_approach_speed_m_s", _MS),
               "arm_joint_rate": ("arm_joint_rate_rad_s", _RADS)},
    "battery": {"start": ("battery_start_percent", _PCT),
                "drain": ("battery_drain_percent_s", _PCTS)},
    "noise": {"position": ("noise_position_m", _M), "velocity": ("noise_velocity_m_s", _MS),
              "yaw": ("noise_yaw_rad", _RAD)},
    "camera": {"markers_visible": ("markers_visible", _ONE)},
    "integration": {"max_step": ("max_step_s", _S), "physics_step": ("physics_step_s", _S)},
    "vehicle": {"mass": ("vehicle_mass_kg", _KG), "thrust_gain": ("thrust_gain_m_s2", _MS2)},
}
_POSITIVE = ("max_speed_m_s", "max_accel_m_s2", "max_yaw_rate_rad_s", "max_step_s",
             "position_gain_1_s", "yaw_gain_1_s", "arm_joint_rate_rad_s",
             "min_approach_speed_m_s", "physics_step_s", "vehicle_mass_kg", "thrust_gain_m_s2")


@dataclass(frozen=True)
class Platform:
    """The physical settings of the rpyt model and the arm (from a sim world, or the defaults
    for a kinematic world): the ground height the body centre stops at, whether the start is
    on the ground, the masses (body, arm links), the thrust gain, the arm's geometry and start
    pose, and the steady wind with its drag (the sim's rotor drag; none in a kinematic world)."""

    ground_z_m: float = 0.0
    landed_at_start: bool = True
    body_mass_kg: float = 3.2
    link_masses_kg: tuple[float, float] = (0.04, 0.03)
    thrust_gain_m_s2: float = 0.18
    link_lengths_m: tuple[float, float] = (0.30, 0.25)
    mount_m: tuple[float, float] = (0.0, -0.10)  # the shoulder in the body (forward, up)
    start_joints_rad: tuple[float, float] = (0.0, 0.0)
    wind_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drag_kg_s: float = 0.0


def load_world(path: Path, base: KinematicConfig | None = None) -> KinematicConfig:
    """A KinematicConfig from a kinematic world file; every problem is an AdapterError with
    file:line:column."""
    from missionlang.loader import load_file

    base = base or KinematicConfig()
    if not path.is_file():
        raise AdapterError(f"kinematic: no such world file: {path}")
    loaded = load_file(path, str(path))
    if not loaded.ok:
        d = loaded.diagnostics[0]
        raise AdapterError(f"{d.file}:{d.line}:{d.column}: {d.message}", d.hint)
    return _config_from(path, loaded, base)


def _config_from(path: Path, loaded: Any, base: KinematicConfig) -> KinematicConfig:
    data = loaded.data

    def fail(where: tuple[str, ...], message: str, hint: str | None = None, *,
             key: bool = False) -> AdapterError:
        m = loaded.source.mark(where, key=key)
        return AdapterError(f"{path}:{m.line}:{m.column}: {message}", hint)

    if not isinstance(data, dict):
        raise fail((), "a kinematic world file is a mapping of sections",
                   "sections: " + ", ".join(_WORLD_KEYS) + " (or a sim world: 'world: 1')")
    changes: dict[str, Any] = {}
    for section, body in data.items():
        if section in ("missionlang", "name", "description"):
            continue
        keys = _WORLD_KEYS.get(section)
        if keys is None:
            raise fail((section,), f"unknown section '{section}'",
                       suggestion_hint(section, _WORLD_KEYS, "sections"), key=True)
        if not isinstance(body, dict):
            raise fail((section,), f"'{section}' must be a mapping")
        for key, raw in body.items():
            spec = keys.get(key)
            if spec is None:
                raise fail((section, key), f"unknown key '{section}.{key}'",
                           suggestion_hint(key, keys, f"keys of '{section}'"), key=True)
            field_name, dim = spec
            try:
                value = convert(raw, dim)
            except UnitError as exc:
                raise fail((section, key), f"{section}.{key}: {exc.message}", exc.hint) from None
            changes[field_name] = value
    names = {f.name for f in fields(KinematicConfig)}
    assert set(changes) <= names
    config = replace(base, **changes)
    for positive in _POSITIVE:
        if not getattr(config, positive) > 0:
            raise AdapterError(f"{path}: {positive} must be positive")
    return replace(config, markers_visible=int(config.markers_visible))


def read_world(path: Path | None, seed: int) -> tuple[KinematicConfig, Platform, World | None]:
    """The config, the platform and (for a sim world) the sampled World of ``path``; no path
    gives the defaults. A sim world is recognised by its top-level ``world`` key."""
    config = KinematicConfig()
    if path is None:
        return config, _platform(config), None
    from missionlang.loader import load_file
    from missionlang.sim.world import is_world_data

    if not path.is_file():
        raise AdapterError(f"kinematic: no such world file: {path}",
                           "pass a kinematic world file or a sim world (missions/worlds/)")
    loaded = load_file(path, str(path))
    if not loaded.ok:
        d = loaded.diagnostics[0]
        raise AdapterError(f"{d.file}:{d.line}:{d.column}: {d.message}", d.hint)
    if not is_world_data(loaded.data):
        config = _config_from(path, loaded, config)
        return config, _platform(config), None
    return _from_sim_world(path, seed, config)


def _platform(config: KinematicConfig) -> Platform:
    return Platform(landed_at_start=config.start_z_m <= 0.0,
                    body_mass_kg=config.vehicle_mass_kg,
                    thrust_gain_m_s2=config.thrust_gain_m_s2)


def _from_sim_world(path: Path, seed: int, config: KinematicConfig
                    ) -> tuple[KinematicConfig, Platform, World]:
    from missionlang.diagnostics import MissionError
    from missionlang.sim.world import load_world as load_sim_world

    try:
        world = load_sim_world(path, seed)
    except MissionError as exc:
        raise AdapterError(f"kinematic: {exc}",
                           "run 'missionlang validate' on the world file") from None
    start, v = world.start, world.vehicle
    landed = start.z_m <= LANDED_HEIGHT_M
    joints = (ARM_FORWARD_RAD if world.wall is not None
              else ARM_FOLDED_RAD if landed else ARM_START_RAD)
    config = replace(config, start_x_m=start.x_m, start_y_m=0.0,
                     start_z_m=LANDED_HEIGHT_M if landed else start.z_m,
                     vehicle_mass_kg=v.mass_kg)
    platform = Platform(
        ground_z_m=LANDED_HEIGHT_M, landed_at_start=landed, body_mass_kg=v.mass_kg,
        link_masses_kg=v.arm.link_masses_kg, thrust_gain_m_s2=config.thrust_gain_m_s2,
        link_lengths_m=v.arm.link_lengths_m, mount_m=(v.arm.mount_x_m, v.arm.mount_z_m),
        start_joints_rad=joints, wind_m_s=(world.wind.x_m_s, 0.0, world.wind.z_m_s),
        drag_kg_s=LINEAR_DRAG_KG_S)
    return config, platform, world
