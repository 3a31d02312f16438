"""Action declarations: what may appear in ``enter``, ``exit`` and ``do`` lists.

An action is written as a bare name (``- release_gripper``) or a one-key mapping whose value is
its argument (``- log: picked``). The core actions are declared here; plugins add more through
the entry-point group ``missionlang.actions`` (objects of type ActionSpec). The compiler checks
each written action against its spec; the interpreter executes them. Imports only the registry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from missionlang.registry import ACTION_GROUP, Registry


@dataclass(frozen=True)
class ActionSpec:
    name: str
    doc: str
    # JSON Schema of the argument; None means the action takes no argument.
    args_schema: Mapping[str, Any] | None = None
    # 'event' when the argument names an event that must be declared in the catalogue.
    refers_to: str | None = None
    examples: tuple[str, ...] = field(default=())
    # What the interpreter calls for a plugin action: run(ctx, argument); ctx has signals, t and
    # state. The core actions (log, emit) are carried out by the interpreter itself.
    run: Callable[[Any, Any], None] | None = field(default=None, compare=False)


CORE_ACTIONS: tuple[ActionSpec, ...] = (
    ActionSpec("log", "Write a line to the run log.", {"type": "string", "minLength": 1},
               examples=("- log: package grasped",)),
    ActionSpec("emit", "Raise an event, handled at the next tick like an external one.",
               {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_]*$"}, refers_to="event",
               examples=("- emit: pick",)),
)


def _check_action(obj: Any) -> str | None:
    if not isinstance(obj, ActionSpec):
        return "it is not a missionlang.actions.ActionSpec"
    return None


_actions: Registry[ActionSpec] | None = None


def actions() -> Registry[ActionSpec]:
    """The process-wide action registry, holding the core actions and plugin actions."""
    global _actions
    if _actions is None:
        _actions = Registry(ACTION_GROUP, "action", _check_action)
        for spec in CORE_ACTIONS:
            _actions.register(spec)
    return _actions
