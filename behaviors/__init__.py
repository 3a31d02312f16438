"""missionlang's built-in behaviors, one module each.

Installed as the package ``missionlang_behaviors`` and registered through the entry-point group
``missionlang.behaviors``, exactly as a third-party plugin package would be; nothing in
``missionlang`` imports this package directly.
"""
