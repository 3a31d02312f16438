"""``missionlang behaviors [NAME] [--json] [--markdown] [--strict]``: list the behaviors, or show
one; ``--markdown`` writes the reference page docs/behaviors.md is generated from."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from missionlang.behavior import Behavior
    from missionlang.registry import Entry, Registry


def register(app: typer.Typer) -> None:
    @app.command("behaviors")
    def behaviors_command(
        name: Annotated[str | None, typer.Argument(
            help="Show this behavior in detail: params, outcomes, signals.")] = None,
        as_json: Annotated[bool, typer.Option(
            "--json", help="Print JSON: a list of behaviors, or one behavior.")] = False,
        strict: Annotated[bool, typer.Option(
            "--strict", help="Exit 1 when a plugin fails to load.")] = False,
        markdown: Annotated[bool, typer.Option(
            "--markdown", help="Print the Markdown reference of every behavior (the source "
                               "of docs/behaviors.md).")] = False,
    ) -> None:
        """List the registered behavior plugins, or show one (ranges are in SI units)."""
        import json

        from missionlang.registry import RegistryError, behaviors

        registry = behaviors()
        if name is None:
            rows = [_describe_safely(registry, n) for n in registry.names()]
            if markdown:
                typer.echo(markdown_reference(rows), nl=False)
            elif as_json:
                typer.echo(json.dumps(rows, indent=2))
            else:
                typer.echo(_table_text(rows))
            broken = [row for row in rows if row["error"]]
            if broken and not as_json:
                typer.echo(f"warning: {len(broken)} of {len(rows)} behavior"
                           f"{'s' * (len(rows) != 1)} could not be loaded or described "
                           "(ERROR rows); --strict makes this exit 1", err=True)
            raise typer.Exit(1 if strict and broken else 0)
        try:
            registry.get(name)
        except RegistryError as exc:  # unknown (with did-you-mean) or failed to load
            typer.echo(f"error: {exc.message}", err=True)
            if exc.hint:
                typer.echo(f"hint: {exc.hint}", err=True)
            raise typer.Exit(1) from None
        except Exception:
            pass  # a plugin's own fault, e.g. in the registry's class check: reported below
        info = _describe_safely(registry, name)
        if info["error"]:
            typer.echo(f"error: {info['error']}", err=True)
            raise typer.Exit(1)
        if as_json:
            typer.echo(json.dumps(info, indent=2))
        else:
            typer.echo(_detail_text(info))


# ---------------------------------------------------------------------------- data


def _describe_safely(registry: Registry[type[Behavior]], name: str) -> dict[str, Any]:
    """The description of one behavior, or a row carrying why it could not be loaded."""
    entry = registry.entry(name)
    try:
        return _describe(registry, name, registry.get(name), entry)
    except Exception as exc:  # one broken plugin must not take the listing down
        message = getattr(exc, "message", None) or (
            f"behavior '{name}' could not be described: {type(exc).__name__}: {exc}")
        return {
            "name": name,
            "package": entry.package if entry else None,
            "entry": entry.target if entry else None,
            "summary": None, "params": [], "success_outcomes": [], "failure_outcomes": [],
            "can_block": None, "reads": [], "publishes": [],
            "error": message,
        }


def _describe(registry: Registry[type[Behavior]], name: str, cls: type[Behavior],
              entry: Entry | None) -> dict[str, Any]:
    schema = cls.params_schema
    props = schema.get("properties", {})
    required = set(schema.get("required", ()))
    return {
        "name": name,
        # A class added with register() has no distribution behind it.
        "package": entry.package if entry else None,
        "entry": entry.target if entry else f"{cls.__module__}:{cls.__qualname__}",
        "summary": cls.summary,
        "params": [_param(key, prop, key in required) for key, prop in props.items()
                   if isinstance(prop, Mapping)],
        "success_outcomes": list(cls.success_outcomes),
        "failure_outcomes": list(cls.failure_outcomes),
        "can_block": cls.can_block,
        "reads": [_read(registry, signal) for signal in cls.reads],
        "publishes": [_signal(spec.name, spec.type.value, spec.unit, spec.doc)
                      for spec in cls.publishes],
        "error": None,
    }


def _param(key: str, prop: Mapping[str, Any], required: bool) -> dict[str, Any]:
    from missionlang.behavior import UNIT_KEYWORD

    unit = prop.get(UNIT_KEYWORD)
    bounds: dict[str, Any] = {}
    # A quantity keeps its range on the number branch of its anyOf (see quantity_param).
    branches = [prop, *(b for b in prop.get("anyOf", ()) if isinstance(b, Mapping)
                        and b.get("type") in ("number", "integer"))]
    for branch in branches:
        for key_in, key_out in (("minimum", "minimum"), ("maximum", "maximum"),
                                ("exclusiveMinimum", "exclusive_minimum"),
                                ("exclusiveMaximum", "exclusive_maximum")):
            if key_in in branch:
                bounds.setdefault(key_out, branch[key_in])
    return {
        "name": key,
        "type": "quantity" if unit is not None else _type_of(prop),
        "unit": unit,
        "default": prop.get("default"),
        "minimum": bounds.get("minimum"),
        "maximum": bounds.get("maximum"),
        "exclusive_minimum": bounds.get("exclusive_minimum"),
        "exclusive_maximum": bounds.get("exclusive_maximum"),
        "required": required,
        "description": prop.get("description"),
    }


def _type_of(prop: Mapping[str, Any]) -> str:
    kind = prop.get("type")
    if isinstance(kind, str):
        return kind
    if isinstance(kind, list):
        return "|".join(str(k) for k in kind)
    if "enum" in prop:
        return "enum"
    if "const" in prop:
        return "const"
    alternatives = prop.get("anyOf") or prop.get("oneOf")
    if isinstance(alternatives, list):
        kinds = [_type_of(a) for a in alternatives if isinstance(a, Mapping)]
        return "|".join(dict.fromkeys(kinds)) or "any"
    return "any"


def _read(registry: Registry[type[Behavior]], name: str) -> dict[str, Any]:
    from missionlang.signals import STANDARD_SIGNALS

    spec = STANDARD_SIGNALS.get(name)
    if spec is None:
        # Not a standard signal: another behavior may publish it; only then pay for loading
        # the other plugins.
        for other in registry.names():
            try:
                spec = next((s for s in registry.get(other).publishes if s.name == name), None)
            except Exception:  # a broken plugin only hides its own signals
                continue
            if spec is not None:
                break
    if spec is None:
        return _signal(name, None, None, None)
    return _signal(spec.name, spec.type.value, spec.unit, spec.doc)


def _signal(name: str, kind: str | None, unit: str | None, doc: str | None) -> dict[str, Any]:
    return {"name": name, "type": kind, "unit": unit, "doc": doc}


# ---------------------------------------------------------------------------- text


def _columns(rows: Sequence[Sequence[str]], header: Sequence[str] | None = None,
             indent: str = "") -> str:
    """Left-aligned columns; the last one is not padded so long summaries do not pad lines."""
    table = [header, *rows] if header else list(rows)
    widths = [max(len(r[i]) for r in table) for i in range(len(table[0]) - 1)]
    lines = []
    for row in table:
        cells = [cell.ljust(width) for cell, width in zip(row, widths, strict=False)]
        lines.append((indent + "  ".join([*cells, row[-1]])).rstrip())
    return "\n".join(lines)


def _names(items: Sequence[str]) -> str:
    return ", ".join(items) if items else "-"


def _table_text(rows: Sequence[Mapping[str, Any]]) -> str:
    if not rows:
        return "no behaviors are registered"
    cells = []
    for row in rows:
        if row["error"]:
            cells.append([row["name"], row["package"] or "-", "-", "-",
                          f"ERROR: {row['error']}"])
        else:
            cells.append([row["name"], row["package"] or "(registered)",
                          _names(row["success_outcomes"]), _names(row["failure_outcomes"]),
                          row["summary"] or ""])
    table = _columns(cells, ["NAME", "PACKAGE", "SUCCESS", "FAILURE", "SUMMARY"])
    return (f"{table}\n\nEvery behavior can also end with 'error'. "
            "Details: missionlang behaviors NAME")


def _show(value: Any) -> str:
    import json

    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{value:g}"
    return json.dumps(value)


def _range(param: Mapping[str, Any]) -> str:
    parts = []
    for key, sign in (("minimum", ">="), ("exclusive_minimum", ">"), ("maximum", "<="),
                      ("exclusive_maximum", "<")):
        if param[key] is not None:
            parts.append(f"{sign} {param[key]:g}" if isinstance(param[key], (int, float))
                         else f"{sign} {param[key]}")
    return ", ".join(parts) or "-"


def _signal_rows(signals: Sequence[Mapping[str, Any]]) -> list[list[str]]:
    return [[s["name"], s["type"] or "?", s["unit"] or "-", s["doc"] or ""] for s in signals]


def _detail_text(info: Mapping[str, Any]) -> str:
    out = [f"{info['name']}: {info['summary']}", ""]
    out.append(_columns([
        ["package", info["package"] or "(registered with register())"],
        ["entry", info["entry"]],
        ["blocks", "yes: a state running it needs a timeout edge" if info["can_block"]
         else "no: it ends by itself"],
    ], indent="  "))
    out += ["", "params (ranges and bare-number defaults in SI units):"]
    if info["params"]:
        out.append(_columns([
            [p["name"] + (" (required)" if p["required"] else ""), p["type"], p["unit"] or "-",
             _show(p["default"]), _range(p), p["description"] or ""]
            for p in info["params"]], ["NAME", "TYPE", "UNIT", "DEFAULT", "RANGE", "DESCRIPTION"],
            indent="  "))
    else:
        out.append("  none")
    out += ["", "outcomes:", _columns([
        ["success", _names(info["success_outcomes"])],
        ["failure", _names(info["failure_outcomes"])],
        ["error", "always possible: it raised, returned garbage or commanded NaN"],
    ], indent="  ")]
    for key in ("reads", "publishes"):
        out += ["", f"{key}:"]
        if info[key]:
            out.append(_columns(_signal_rows(info[key]), ["NAME", "TYPE", "UNIT", "DOC"],
                                indent="  "))
        else:
            out.append("  none")
    return "\n".join(out)


# ---------------------------------------------------------------------------- markdown


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_reference(rows: Sequence[Mapping[str, Any]]) -> str:
    """docs/behaviors.md: one section per behavior, from its own declarations."""
    out = ["# Behaviors", "",
           "Generated by `missionlang behaviors --markdown` from each behavior's own schema, "
           "outcomes and signals; tests/test_docs.py fails when this file is stale. Ranges and "
           "bare-number defaults are in SI units. Every behavior can also end with `error` "
           "(it raised, returned garbage or commanded NaN).", ""]
    out += ["| behavior | success | failure | summary |", "|---|---|---|---|"]
    for row in rows:
        out.append(f"| [`{row['name']}`](#{row['name']}) | {_names(row['success_outcomes'])} "
                   f"| {_names(row['failure_outcomes'])} | {_cell(row['summary'] or '')} |")
    for row in rows:
        out += ["", f"## {row['name']}", ""]
        if row["error"]:
            out.append(f"Could not be loaded: {_cell(row['error'])}")
            continue
        out.append(row["summary"] or "")
        out += ["", "It " + ("can run forever: a state running it needs a timeout edge."
                             if row["can_block"] else "ends by itself.")]
        out += ["", "| param | type | unit | default | range | description |",
                "|---|---|---|---|---|---|"]
        for p in row["params"]:
            name = f"`{p['name']}`" + (" (required)" if p["required"] else "")
            out.append(f"| {name} | {p['type']} | {p['unit'] or '-'} | "
                       f"{_cell(_show(p['default']))} | {_range(p)} | "
                       f"{_cell(p['description'] or '')} |")
        if not row["params"]:
            out.append("| none | | | | | |")
        out += ["", f"Outcomes: success {_names(row['success_outcomes'])}; failure "
                f"{_names(row['failure_outcomes'])}."]
        for key in ("reads", "publishes"):
            signals = row[key]
            listed = ", ".join(f"`{s['name']}`" + (f" ({s['unit']})" if s["unit"] else "")
                               for s in signals) or "none"
            out += ["", f"{key.capitalize()}: {listed}."]
    return "\n".join(out) + "\n"
