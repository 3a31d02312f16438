"""Plugin registries: entry points listed without importing, loaded on first use, failures named
by package and entry while the other plugins keep working."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest

from missionlang.behavior import Behavior, BehaviorContext, Status, StepResult
from missionlang.registry import (
    BEHAVIOR_GROUP,
    PluginLoadError,
    Registry,
    RegistryError,
    UnknownPlugin,
    _check_behavior_class,
    behaviors,
)


@dataclass(frozen=True)
class _FakeDist:
    name: str


@dataclass(frozen=True)
class _FakeEntryPoint:
    """What the registry reads of an importlib.metadata entry point."""

    name: str
    value: str
    group: str
    dist: _FakeDist


def _ep(name: str, value: str, dist: str) -> Any:
    return _FakeEntryPoint(name, value, BEHAVIOR_GROUP, _FakeDist(dist))


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "good_plugin.py").write_text(
        "from missionlang.behavior import Behavior, StepResult, Status\n"
        "class Good(Behavior):\n"
        "    name = 'good'\n"
        "    def step(self, ctx, t):\n"
        "        return StepResult(Status.RUNNING)\n")
    (tmp_path / "broken_plugin.py").write_text("import not_a_real_module_xyz\n")
    (tmp_path / "notabehavior_plugin.py").write_text("class Thing:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def _registry(monkeypatch: pytest.MonkeyPatch, eps: list[Any]) -> Registry[type[Behavior]]:
    monkeypatch.setattr(metadata, "entry_points", lambda group=None: [e for e in eps
                                                                       if e.group == group])
    return Registry(BEHAVIOR_GROUP, "behavior", _check_behavior_class)


def test_names_are_listed_without_importing(plugin_dir: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    reg = _registry(monkeypatch, [_ep("good", "good_plugin:Good", "acme-behaviors")])
    sys.modules.pop("good_plugin", None)
    assert reg.names() == ["good"]
    assert "good_plugin" not in sys.modules
    cls = reg.get("good")
    assert cls.name == "good" and "good_plugin" in sys.modules


def test_a_broken_plugin_is_named_and_the_others_work(plugin_dir: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    reg = _registry(monkeypatch, [
        _ep("good", "good_plugin:Good", "acme-behaviors"),
        _ep("broken", "broken_plugin:Broken", "shaky-behaviors"),
        _ep("thing", "notabehavior_plugin:Thing", "odd-behaviors"),
    ])
    with pytest.raises(PluginLoadError) as err:
        reg.get("broken")
    assert "shaky-behaviors" in err.value.message
    assert "broken = broken_plugin:Broken" in err.value.message
    assert "ModuleNotFoundError" in err.value.message
    with pytest.raises(PluginLoadError, match="not a subclass"):
        reg.get("thing")
    assert reg.get("good").name == "good"
    loaded = dict(reg.load_all())
    assert isinstance(loaded["broken"], PluginLoadError) and loaded["good"].name == "good"


def test_unknown_name_suggests(monkeypatch: pytest.MonkeyPatch, plugin_dir: Path) -> None:
    reg = _registry(monkeypatch, [_ep("good", "good_plugin:Good", "acme")])
    with pytest.raises(UnknownPlugin) as err:
        reg.get("goood")
    assert "did you mean 'good'" in (err.value.hint or "")


class Tmp(Behavior):
    name = "tmp_behavior"

    def step(self, ctx: BehaviorContext, t: float) -> StepResult:
        return StepResult(Status.RUNNING)


def test_register_and_unregister() -> None:
    reg = behaviors()
    reg.register(Tmp)
    try:
        assert reg.get("tmp_behavior") is Tmp
        with pytest.raises(RegistryError, match="already registered"):
            reg.register(Tmp)
        reg.register(Tmp, replace=True)
    finally:
        reg.unregister("tmp_behavior")
    assert "tmp_behavior" not in reg.names()


def test_register_checks_the_class() -> None:
    class NoName(Tmp):
        name = ""

    class BadOutcomes(Tmp):
        name = "bad_outcomes"
        success_outcomes = ("x",)
        failure_outcomes = ("x",)

    reg = behaviors()
    with pytest.raises(RegistryError):
        reg.register(NoName)
    with pytest.raises(RegistryError, match="both as success and as failure"):
        reg.register(BadOutcomes)
    with pytest.raises(RegistryError):
        reg.register(object)  # type: ignore[arg-type]

    class UnknownResource(Tmp):
        name = "unknown_resource"
        needs = {"coffee": None}

    class UndeclaredOutcome(Tmp):
        name = "undeclared_outcome"
        needs = {"arm_power": "unpowered"}  # not among its failure_outcomes

    with pytest.raises(RegistryError, match="'coffee', which is not a resource"):
        reg.register(UnknownResource)
    with pytest.raises(RegistryError, match="outcome 'unpowered', which is not one of"):
        reg.register(UndeclaredOutcome)


def test_builtins_come_through_entry_points() -> None:
    entry = behaviors().entry("wait")
    assert entry is not None and entry.package == "missionlang"
    assert entry.target == "missionlang_behaviors.wait:Wait"
    assert behaviors().get("wait").name == "wait"


def test_register_refuses_common_declaration_mistakes() -> None:
    class StringOutcomes(Tmp):
        name = "string_outcomes"
        success_outcomes = ("done")  # type: ignore[assignment]  # a string, not a tuple

    class RunningOutcome(Tmp):
        name = "running_outcome"
        success_outcomes = ("running",)

    class OddOutcomes(Tmp):
        name = "odd_outcomes"
        failure_outcomes = 3  # type: ignore[assignment]

    reg = behaviors()
    with pytest.raises(RegistryError, match="must be a tuple"):
        reg.register(StringOutcomes)
    with pytest.raises(RegistryError, match="'running' is not an outcome"):
        reg.register(RunningOutcome)
    with pytest.raises(RegistryError, match="must be a tuple"):
        reg.register(OddOutcomes)


def test_register_does_not_silently_shadow_an_installed_plugin() -> None:
    class Impostor(Tmp):
        name = "wait"

    with pytest.raises(RegistryError, match="already registered"):
        behaviors().register(Impostor)
    assert behaviors().get("wait").__name__ == "Wait"
