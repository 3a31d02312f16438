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

from missionlang.adapters.base import Adapter, AdapterError, check_adapter_class
from missionlang.registry import Registry

__all__ = ["ADAPTER_GROUP", "DEFAULT_ADAPTER", "Adapter", "AdapterError", "adapters",
           "choose_adapter"]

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
