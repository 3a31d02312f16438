"""Plugin registries: behaviors (and actions) found through entry points, loaded on first use.

Names are listed from entry-point metadata without importing any plugin; a plugin's module is
imported when it is first asked for. A plugin that fails to import is reported by package and
entry while the others keep working. Built-in behaviors register through the same entry-point
group (``missionlang.behaviors``) a third-party package would use; ``register()`` adds classes
directly (tests, notebooks). Imports only the behavior contract and diagnostics helpers.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Generic, TypeVar

from missionlang.behavior import RESOURCES, Behavior
from missionlang.diagnostics import suggestion_hint

BEHAVIOR_GROUP = "missionlang.behaviors"
ACTION_GROUP = "missionlang.actions"

T = TypeVar("T")


class RegistryError(Exception):
    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.hint = hint


class UnknownPlugin(RegistryError):
    pass


class PluginLoadError(RegistryError):
    pass


@dataclass(frozen=True)
class Entry:
    """Where a plugin comes from: its distribution (package) and its ``module:attr`` target."""

    name: str
    package: str
    target: str


class Registry(Generic[T]):
    def __init__(self, group: str, kind: str, check: Callable[[Any], str | None],
                 discover: bool = True):
        self.group = group
        self.kind = kind
        self._check = check
        self._entries: dict[str, Entry] = {}
        self._loaded: dict[str, T] = {}
        self._failed: dict[str, PluginLoadError] = {}
        self._discovered = not discover

    def _discover(self) -> None:
        if self._discovered:
            return
        self._discovered = True
        for ep in metadata.entry_points(group=self.group):
            package = ep.dist.name if ep.dist is not None else "?"
            self._entries.setdefault(ep.name, Entry(ep.name, package, ep.value))

    def names(self) -> list[str]:
        """Every known name, without importing any plugin."""
        self._discover()
        return sorted(set(self._entries) | set(self._loaded))

    def entry(self, name: str) -> Entry | None:
        self._discover()
        return self._entries.get(name)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.names()

    def get(self, name: str) -> T:
        self._discover()
        if name in self._loaded:
            return self._loaded[name]
        if name in self._failed:
            raise self._failed[name]
        entry = self._entries.get(name)
        if entry is None:
            raise UnknownPlugin(f"unknown {self.kind} '{name}'",
                                hint=suggestion_hint(name, self.names(), f"{self.kind}s"))
        try:
            module_name, _, attr = entry.target.partition(":")
            obj: Any = importlib.import_module(module_name)
            for part in attr.split(".") if attr else ():
                obj = getattr(obj, part)
        except Exception as exc:  # a broken plugin must not take the others down
            err = PluginLoadError(
                f"{self.kind} '{name}' from package '{entry.package}' (entry point "
                f"'{entry.name} = {entry.target}') failed to load: {type(exc).__name__}: {exc}",
                hint=f"fix or reinstall the package '{entry.package}'",
            )
            self._failed[name] = err
            raise err from exc
        problem = self._check(obj)
        if problem:
            err = PluginLoadError(
                f"{self.kind} '{name}' from package '{entry.package}' is not valid: {problem}")
            self._failed[name] = err
            raise err
        self._loaded[name] = obj
        return obj

    def register(self, obj: T, name: str | None = None, *, replace: bool = False) -> T:
        """Add a plugin directly, e.g. from a test; returns it, so it works as a decorator."""
        key = name or getattr(obj, "name", None)
        if not key:
            raise RegistryError(f"a {self.kind} needs a name")
        problem = self._check(obj)
        if problem:
            raise RegistryError(f"{self.kind} '{key}' is not valid: {problem}")
        self._discover()
        if not replace and (key in self._loaded or key in self._entries):
            raise RegistryError(f"{self.kind} '{key}' is already registered",
                                hint="pass replace=True to override it")
        self._loaded[key] = obj
        self._failed.pop(key, None)
        return obj

    def unregister(self, name: str) -> None:
        self._loaded.pop(name, None)
        self._failed.pop(name, None)

    def load_all(self) -> Iterator[tuple[str, T | PluginLoadError]]:
        """Every plugin, loaded, or the error that stopped it."""
        for name in self.names():
            try:
                yield name, self.get(name)
            except PluginLoadError as exc:
                yield name, exc


def _check_behavior_class(obj: Any) -> str | None:
    if not (isinstance(obj, type) and issubclass(obj, Behavior)):
        return "it is not a subclass of missionlang.behavior.Behavior"
    if not obj.name or not obj.name.isidentifier():
        return "its 'name' must be a non-empty identifier"
    if not isinstance(obj.params_schema, Mapping) or obj.params_schema.get("type") != "object":
        return "its params_schema must be a JSON Schema of type 'object'"
    for attr in ("success_outcomes", "failure_outcomes", "reads", "publishes"):
        value = getattr(obj, attr)
        if not isinstance(value, tuple):  # ("done") is a string, not a tuple of one outcome
            return f"its '{attr}' must be a tuple, got {type(value).__name__}"
    names = (*obj.success_outcomes, *obj.failure_outcomes)
    if not all(isinstance(n, str) and n.isidentifier() for n in names):
        return "its outcomes must be identifiers"
    if "running" in names:
        return "'running' is not an outcome (return Status.RUNNING while working)"
    overlap = set(obj.success_outcomes) & set(obj.failure_outcomes)
    if overlap:
        return f"outcomes {sorted(overlap)} are declared both as success and as failure"
    needs = getattr(obj, "needs", {})
    if not isinstance(needs, Mapping):
        return f"its 'needs' must be a mapping, got {type(needs).__name__}"
    for resource, outcome in needs.items():
        if resource not in RESOURCES:
            return (f"its 'needs' names '{resource}', which is not a resource "
                    f"(known: {', '.join(RESOURCES)})")
        if outcome is not None and outcome not in obj.failure_outcomes:
            return (f"its 'needs' reports the loss of '{resource}' with outcome '{outcome}', "
                    "which is not one of its failure_outcomes")
    return None


_behaviors: Registry[type[Behavior]] | None = None


def behaviors() -> Registry[type[Behavior]]:
    """The process-wide behavior registry."""
    global _behaviors
    if _behaviors is None:
        _behaviors = Registry(BEHAVIOR_GROUP, "behavior", _check_behavior_class)
    return _behaviors


def register(cls: type[Behavior], name: str | None = None, *, replace: bool = False
             ) -> type[Behavior]:
    """Register a behavior class with the process-wide registry."""
    return behaviors().register(cls, name, replace=replace)
