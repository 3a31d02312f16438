"""Platform adapters and their registry (entry-point group ``missionlang.adapters``).

Owns the process-wide adapter registry (the same :class:`~missionlang.registry.Registry` the
behaviors use: names listed from entry points without importing, loaded on first use, a failed
import named by package and entry) and the choice of the adapter a run uses. The built-in
adapters, ``kinematic`` (a deterministic test double), ``replay`` (plays a run log back) and
``sim`` (the pymunk simulation, the default), register through the same entry points a
third-party adapter package would use; nothing here imports them directly.

Imports the registry and the adapter interface; must not import the interpreter, runner or CLI.
"""

from __future__ import annotations

from pathlib import Path

from missionlang.adapters.base import Adapter, AdapterError, check_adapter_class
from missionlang.registry import Registry

__all__ = ["ADAPTER_GROUP", "DEFAULT_ADAPTER", "Adapter", "AdapterError", "adapters",
           "choose_adapter", "mission_world"]

ADAPTER_GROUP = "missionlang.adapters"

# The adapter `missionlang run` (and a scenario) uses when neither --adapter nor the mission
# names an installed one: the embedded pymunk simulation.
DEFAULT_ADAPTER = "sim"

_adapters: Registry[type[Adapter]] | None = None


def adapters() -> Registry[type[Adapter]]:
    """The process-wide adapter registry."""
    global _adapters
    if _adapters is None:
        _adapters = Registry(ADAPTER_GROUP, "adapter", check_adapter_class)
    return _adapters


def choose_adapter(requested: str | None, mission_adapter: str | None,
                   registry: Registry[type[Adapter]] | None = None) -> tuple[str, str | None]:
    """The adapter name to run with, and a note for the user when the mission's own choice
    could not be honoured. ``requested`` (``--adapter``) wins and is not checked here: an
    unknown name fails with a did-you-mean when it is loaded."""
    if requested:
        return requested, None
    reg = registry or adapters()
    if mission_adapter:
        if mission_adapter in reg:
            return mission_adapter, None
        return DEFAULT_ADAPTER, (f"the mission asks for adapter '{mission_adapter}', which is "
                                 f"not installed; running on '{DEFAULT_ADAPTER}'")
    return DEFAULT_ADAPTER, None


def mission_world(world: str | Path | None, mission_adapter: str | None, name: str,
                  adapter_cls: type[Adapter]) -> Path | None:
    """The mission's own ``world:`` for a run on adapter ``name``: given to the adapter the
    mission names, and to one that reads that adapter's world files (``reads_worlds_of``),
    which gets that adapter's default world when the mission names none; None for any other
    (its own default world)."""
    meant_for = mission_adapter or DEFAULT_ADAPTER
    if name == meant_for:
        return None if world is None else Path(world)
    if meant_for in adapter_cls.reads_worlds_of:
        return Path(world) if world is not None else adapter_cls.reads_worlds_of[meant_for]
    return None
