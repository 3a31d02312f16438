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
    # state. The core actions (log, emit, set, clear) are carried out by the interpreter itself.
    run: Callable[[Any, Any], None] | None = field(default=None, compare=False)
    # The adapter commands the action sends, from its (compiled) argument: they go out with
    # the tick's commands, the running behavior's taking precedence on the same key.
    commands: Callable[[Any], Mapping[str, Any]] | None = field(default=None, compare=False)


_IDENTIFIER = {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_]*$"}


def _release_commands(_: Any) -> Mapping[str, Any]:
    return {"gripper": "release"}


def _estimator_commands(arg: Any) -> Mapping[str, Any]:
    return {"estimator": dict(arg)}


CORE_ACTIONS: tuple[ActionSpec, ...] = (
    ActionSpec("log", "Write a line to the run log.", {"type": "string", "minLength": 1},
               examples=("- log: package grasped",)),
    ActionSpec("emit", "Raise an event, handled at the next tick like an external one.",
               _IDENTIFIER, refers_to="event", examples=("- emit: pick",)),
    ActionSpec("set", "Give mission variables new values (a number, a quantity, true/false, "
               "or a $param); read them as var.NAME.",
               {"type": "object", "minProperties": 1,
                "additionalProperties": {"type": ["number", "boolean", "string"]}},
               refers_to="variable", examples=("- set: {carrying: true}",)),
    ActionSpec("clear", "Give mission variables their initial values back.",
               {"anyOf": [_IDENTIFIER, {"type": "array", "minItems": 1, "items": _IDENTIFIER}]},
               refers_to="variable", examples=("- clear: carrying",)),
    ActionSpec("release", "Release the gripper (the magnet flips its polarity): the command "
               "gripper: release.", None, commands=_release_commands),
    ActionSpec("estimator", "Change the estimators, as the original does around contact: "
               "thrust_gain 'pickup' (adapt fast to a new payload), 'freeze' (hold kt while "
               "pressing) or 'default'; contact_force 'reset'. The command estimator: {...}.",
               {"type": "object", "minProperties": 1, "additionalProperties": False,
                "properties": {"thrust_gain": {"enum": ["pickup", "freeze", "default"]},
                               "contact_force": {"enum": ["reset"]}}},
               examples=("- estimator: {thrust_gain: freeze, contact_force: reset}",),
               commands=_estimator_commands),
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
