"""Where the files missionlang ships are: the JSON Schemas, the default worlds, the examples.

In a wheel (``pip install missionlang``, or ``pip install .``) they are package data under
``missionlang/``: the build copies the repository's top-level ``schemas/``, ``missions/worlds/``,
``missions/`` and ``scenarios/`` there (pyproject.toml, ``force-include``). Run from a source
checkout instead (an editable install, or ``PYTHONPATH=src``), the package has no such copies
and they are read from the checkout itself. Nothing else in missionlang knows either layout.
Standard library only; nothing is read at import.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["ResourceMissing", "examples_dir", "resource_dir", "schema_path", "worlds_dir"]

# package data folder (inside missionlang/) -> the same folder in a source checkout
_CHECKOUT = {
    "schemas": ("schemas",),
    "worlds": ("missions", "worlds"),
    "examples/missions": ("missions",),
    "examples/scenarios": ("scenarios",),
}


class ResourceMissing(RuntimeError):
    """A shipped folder is in neither the installed package nor a source checkout: the
    installation is broken (a wheel built without its package data)."""


def resource_dir(name: str) -> Path:
    """The folder ``name`` (a key of the table above) as installed, or in the source checkout."""
    if name not in _CHECKOUT:
        raise KeyError(name)
    packaged = Path(str(resources.files("missionlang"))).joinpath(*name.split("/"))
    if packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parents[2].joinpath(*_CHECKOUT[name])
    if checkout.is_dir() and (checkout.parents[len(_CHECKOUT[name]) - 1] / "pyproject.toml"
                              ).is_file():
        return checkout
    raise ResourceMissing(
        f"missionlang's {name} folder is missing from the installation ({packaged}); "
        "reinstall missionlang from a wheel or sdist built with its package data")


def schema_path(filename: str) -> Path:
    """One of the shipped JSON Schemas (mission, scenario, world)."""
    return resource_dir("schemas") / filename


def worlds_dir() -> Path:
    """The shipped simulation worlds (table_shelf.yaml is the default)."""
    return resource_dir("worlds")


def examples_dir() -> tuple[Path, Path]:
    """The shipped example missions (with lib/ and worlds/) and scenarios."""
    return resource_dir("examples/missions"), resource_dir("examples/scenarios")
