"""Editable installs (``pip install -e .``) that read the built-in behaviors from the checkout.

A normal wheel copies ``behaviors/`` into the package ``missionlang_behaviors`` (pyproject.toml,
``force-include``). An editable wheel would copy it too, so an edited behavior would run stale
until the next install. For editable builds only, this hook ships no copies: it maps the import
name ``missionlang_behaviors`` onto the checkout's ``behaviors/`` folder with the ``editables``
import hook hatchling itself uses, and the schemas, worlds and examples are read from the
checkout by ``missionlang.resources``.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface


class EditableBehaviors(BuildHookInterface):  # type: ignore[misc]
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        if self.target_name != "wheel" or version != "editable":
            return
        from editables import EditableProject

        project = EditableProject("missionlang_behaviors", self.root)
        project.map("missionlang_behaviors", os.path.join(self.root, "behaviors"))
        out = tempfile.mkdtemp(prefix="missionlang-editable-")
        mapping: dict[str, str] = {}
        for name, content in project.files():
            path = os.path.join(out, name)
            with open(path, "w", encoding="utf-8") as f:
                f.write(content)
            mapping[path] = name
        build_data["force_include_editable"] = mapping
        build_data["dependencies"].extend(project.dependencies())
