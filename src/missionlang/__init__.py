"""missionlang: a declarative YAML mission language and interpreter for aerial manipulators.

The package is a one-way pipeline, one module per stage: loader (strict YAML + source map) →
schema (JSON Schema diagnostics) → compiler (registry, units, guards) → ir (frozen dataclasses).
Later stages (interpreter, runner, adapters) import earlier ones, never the reverse. Importing
this package is cheap: heavy dependencies load only where they are used.
"""

__version__ = "0.1.0"
