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
    # Turns the checked argument into what the interpreter gets (quantities to SI); raises
    # ValueError (or UnitError) with a message for the user, which the compiler reports.
    compile: Callable[[Any], Any] | None = field(default=None, compare=False)


_IDENTIFIER = {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_]*$"}


def _release_commands(_: Any) -> Mapping[str, Any]:
    return {"gripper": "release"}


def _estimator_commands(arg: Any) -> Mapping[str, Any]:
    return {"estimator": dict(arg)}


_LENGTH_OR_NUMBER = {"type": ["number", "string"]}


def _arm_pose_compile(arg: Any) -> tuple[float, float]:
    from missionlang.units import Dim, convert

    metre = Dim(m=1)
    return convert(arg["x"], metre), convert(arg["z"], metre)


def _arm_power_commands(arg: Any) -> Mapping[str, Any]:
    return {"arm_power": bool(arg)}


def _arm_pose_commands(arg: Any) -> Mapping[str, Any]:
    return {"arm_cartesian": [arg[0], arg[1]]}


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
    ActionSpec("arm_power", "Switch the arm's motors on (true) or off (false): the command "
               "arm_power.", {"type": "boolean"}, examples=("- arm_power: false",),
               commands=_arm_power_commands),
    ActionSpec("arm_pose", "Send the arm's end effector to x (down from the shoulder) and z "
               "(forward), in the arm frame, while the state's behavior flies: the command "
               "arm_cartesian [x, z]; the arm holds it until told otherwise.",
               {"type": "object", "required": ["x", "z"], "additionalProperties": False,
                "properties": {"x": _LENGTH_OR_NUMBER, "z": _LENGTH_OR_NUMBER}},
               examples=("- arm_pose: {x: 18 cm, z: 51 cm}",),
               commands=_arm_pose_commands, compile=_arm_pose_compile),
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
