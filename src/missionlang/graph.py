"""Mission graphs: the compiled state machine drawn as Graphviz DOT or Mermaid, optionally with a
run log laid over it, and DOT rendered to SVG or PNG by the graphviz ``dot`` program.

Owns the picture of a mission (docs/graph.md): composite states as clusters (DOT
``subgraph cluster_...``, Mermaid ``state X { ... }``), a start point at each initial state,
final states as double circles (Mermaid ``--> [*]``) coloured by success or failure, user-event
edges green and recovery edges red (the paper's Fig. 6), edge labels with the trigger (event,
outcome, ``[guard]`` with its ``for`` duration, ``after`` timeout) and the retry bound, the
give-up edge of a ``retry`` drawn dotted, the interrupts and the built-in ``abort`` drawn once, in
a legend box; and the run overlay (visit counts, the edges taken in bold with their counts,
recovery edges never taken dashed). Output is deterministic: document order throughout, no
paths that depend on the working directory, every label escaped for its format.

Built from the IR (:mod:`missionlang.ir`), never from YAML. Imports only the IR, the run-log
record reader's types (:mod:`missionlang.runlog`) and the standard library (``subprocess`` runs
``dot``); must not import the compiler, the interpreter, the runner or the CLI.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import textwrap
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from missionlang import ir
from missionlang.runlog import RunLogData

__all__ = ["DOT_INSTALL_HINT", "Edge", "GraphError", "RunOverlay", "edges", "find_dot",
           "overlay_from_log", "render_with_dot", "to_dot", "to_mermaid"]

TEXT_FORMATS = ("dot", "mermaid")
IMAGE_FORMATS = ("svg", "png")

# Colours (Material palette): green user events, red recovery edges as in the paper's Fig. 6.
EVENT_COLOR = "#2e7d32"
RECOVERY_COLOR = "#c62828"
PLAIN_COLOR = "#37474f"
INTERRUPT_COLOR = "#e65100"
SUCCESS_FILL = "#e8f5e9"
FAILURE_FILL = "#ffebee"
STATE_FILL = "#eceff1"
UNVISITED_COLOR = "#9e9e9e"
LEGEND_FILL = "#fff8e1"

DOT_INSTALL_HINT = ("install graphviz: 'apt-get install graphviz' (Debian/Ubuntu), "
                    "'brew install graphviz' (macOS) or 'conda install graphviz' (conda)")

_LEFT_BREAK = '<BR/>&#160;&#160;&#160;&#160;'  # a legend line's continuation, indented
_LABEL_WIDTH = 30  # DOT edge labels are wrapped at word boundaries to about this many characters
_BUILTIN_TRIGGERS = ("abort", "unhandled_failure", "fault")


class GraphError(Exception):
    """A problem drawing a graph, said in one line (a run log of another mission, no ``dot``)."""


# ---------------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class Edge:
    """One drawn edge: a transition, or the give-up edge of a transition's ``retry``."""

    id: str  # the transition id (``state#index``); give-up edges add ``!retry``
    source: str  # the state holding the transition (qualified name)
    target: str
    trigger: ir.TriggerKind
    label: str  # trigger and retry text, no colour words
    recovery: bool
    user_event: bool  # an external event (green), not the built-in abort
    give_up: bool = False  # the retry's 'then' edge
    outcome: str | None = None
    description: str = ""
    history: bool = False  # to the target's history (S27): drawn to its H node


def format_duration(seconds: float) -> str:
    """A duration for a label: ``500 ms``, ``1 s``, ``1.5 s``, ``5 min``, ``2 h``."""
    if seconds == 0:
        return "0 s"
    if seconds < 1:
        return f"{seconds * 1000:g} ms"
    if seconds >= 3600 and seconds % 3600 == 0:
        return f"{seconds / 3600:g} h"
    if seconds >= 60 and seconds % 60 == 0:
        return f"{seconds / 60:g} min"
    return f"{seconds:g} s"


def _trigger_text(t: ir.Transition) -> str:
    guard = f"[{t.guard.text}]" if t.guard is not None else ""
    if t.trigger is ir.TriggerKind.EVENT:
        return f"{t.event} {guard}".strip()
    if t.trigger is ir.TriggerKind.OUTCOME:
        return f"{t.outcome} {guard}".strip()
    if t.trigger is ir.TriggerKind.AFTER:
        return f"after {format_duration(t.after_s or 0.0)}"
    return guard


def edges(mission: ir.Mission) -> list[Edge]:
    """Every edge of the picture in document order; a transition with ``retry`` gives two."""
    out: list[Edge] = []
    for t in mission.transitions():
        base = _trigger_text(t)
        user_event = t.trigger is ir.TriggerKind.EVENT and t.event != ir.ABORT_EVENT
        label = base
        if t.retry is not None:
            label = f"{base} retry ≤ {t.retry.max}"
        out.append(Edge(t.id, t.source, t.target, t.trigger, label, t.recovery, user_event,
                        outcome=t.outcome, description=t.description, history=t.history))
        if t.retry is not None:
            out.append(Edge(f"{t.id}!retry", t.source, t.retry.then, t.trigger,
                            f"{base}, retries used up (max {t.retry.max})", False, user_event,
                            give_up=True, outcome=t.outcome, description=t.description))
    return out


def _interrupt_text(it: ir.Interrupt) -> str:
    parts = []
    if it.event is not None:
        parts.append(f"event {it.event}")
    if it.guard is not None:
        parts.append(f"[{it.guard.text}]")
    return " ".join(parts)


def legend_lines(mission: ir.Mission, overlay: RunOverlay | None) -> list[str]:
    """The legend's text lines (interrupts, the built-in abort, the safe state), format-free."""
    lines = []
    for it in mission.interrupts:
        line = f"{it.index + 1}. {_interrupt_text(it)} → {it.target}"
        if it.history:
            line += ".history"
        if it.except_states:
            # The IR lists every descendant of an excepted state; name only the outermost.
            named = sorted(n for n in it.except_states
                           if not any(a in it.except_states for a in mission.ancestors(n)[1:]))
            line += f" (except {', '.join(named)})"
        if overlay is not None:
            line += f" {_times(overlay.interrupts.get(it.index, 0))}"
        lines.append(line)
    if mission.safe_state is not None:
        abort = f"abort (built in), unhandled failures → {mission.safe_state} (safe state)"
    else:
        abort = "abort (built in), unhandled failures: the mission ends in failure"
    if overlay is not None:
        fired = sum(overlay.builtin.values())
        abort += f" {_times(fired)}"
    lines.append(abort)
    return lines


def _times(n: int) -> str:
    return f"(taken {n}×)" if n else "(never taken)"


# ---------------------------------------------------------------------------------- run overlay
@dataclass
class RunOverlay:
    """What one run did, per element of the mission: the counts the overlay draws."""

    visits: dict[str, int] = field(default_factory=dict)  # state → times entered
    taken: dict[str, int] = field(default_factory=dict)  # edge id → times fired
    interrupts: dict[int, int] = field(default_factory=dict)  # interrupt index → times fired
    builtin: dict[str, int] = field(default_factory=dict)  # abort / unhandled_failure / fault
    outcome: str | None = None  # the run's end: success, failure, timeout, interrupted
    transitions: int = 0


def _domain(mission: ir.Mission, owner: str, target: str) -> str | None:
    """The state below which a transition exits and enters (docs/semantics.md S9)."""
    domain = mission.states[owner].parent
    while domain is not None and not target.startswith(domain + "."):
        domain = mission.states[domain].parent
    return domain


def overlay_from_log(mission: ir.Mission, log: RunLogData) -> RunOverlay:
    """Count visits and edges of a run log written for ``mission``; a :class:`GraphError` when
    the log is of another mission (another name, or states and transitions it does not have)."""
    name = log.header.get("mission_name")
    where = str(log.path)
    if name != mission.name:
        raise GraphError(f"{where} is a run log of mission '{name}', not of '{mission.name}'")
    states = mission.states

    def mismatch(what: str) -> GraphError:
        return GraphError(f"{where} does not match mission '{mission.name}': {what} (was the "
                          "log written with another version of the mission?)")

    ov = RunOverlay()
    for s in mission.ancestors(mission.leaf_of(mission.initial)):
        ov.visits[s] = 1  # start: the initial state and its initial children
    for rec in log.transitions():
        src, dst, tid = rec.get("from"), rec.get("to"), rec.get("transition")
        trigger = rec.get("trigger")
        if not isinstance(src, str) or src not in states:
            raise mismatch(f"the log names state '{src}'")
        if not isinstance(dst, str) or dst not in states:
            raise mismatch(f"the log names state '{dst}'")
        owner: str = src
        target = mission.safe_state
        if trigger in _BUILTIN_TRIGGERS:
            ov.builtin[str(trigger)] = ov.builtin.get(str(trigger), 0) + 1
            if target is None or src == dst:
                ov.transitions += 1
                continue  # no safe state to go to: the mission ended where it was
        elif isinstance(tid, str) and tid.startswith("interrupt#"):
            index = _index(tid)
            if index is None or index >= len(mission.interrupts):
                raise mismatch(f"the log names interrupt '{tid}'")
            target = mission.interrupts[index].target
            ov.interrupts[index] = ov.interrupts.get(index, 0) + 1
        else:
            state, _, _ = str(tid).partition("#")
            index = _index(str(tid))
            if state not in states or index is None or index >= len(states[state].transitions):
                raise mismatch(f"the log names transition '{tid}'")
            tr = states[state].transitions[index]
            owner, target = state, tr.target
            key = tr.id
            if rec.get("retry_exhausted") and tr.retry is not None:
                target, key = tr.retry.then, f"{tr.id}!retry"
            ov.taken[key] = ov.taken.get(key, 0) + 1
        if target is None:  # unreachable: a built-in rule without a safe state ends above
            continue
        ov.transitions += 1
        if dst != target and not dst.startswith(target + "."):
            raise mismatch(f"'{tid}' went to '{dst}', which is not in '{target}'")
        domain = _domain(mission, owner, target)
        for s in mission.ancestors(dst):
            if s == domain:
                break
            ov.visits[s] = ov.visits.get(s, 0) + 1
    end = log.end
    if end is not None and isinstance(end.get("outcome"), str):
        ov.outcome = end["outcome"]
    return ov


def _index(tid: str) -> int | None:
    _, sep, tail = tid.rpartition("#")
    return int(tail) if sep and tail.isdigit() else None


# ---------------------------------------------------------------------------------- shared layout
def _children(mission: ir.Mission, parent: str | None) -> tuple[str, ...]:
    return mission.top_level if parent is None else mission.states[parent].children


def _used_file(mission: ir.Mission, state: ir.State) -> str | None:
    """The sub-mission file relative to the root mission's folder (independent of the cwd)."""
    if state.used_file is None:
        return None
    base = os.path.dirname(os.path.abspath(mission.file))
    return Path(os.path.relpath(os.path.abspath(state.used_file), base)).as_posix()


def _is_within(name: str, scope: str) -> bool:
    return name == scope or name.startswith(scope + ".")


def _final_child(mission: ir.Mission, composite: str, kind: ir.FinalKind | None) -> str | None:
    for child in mission.states[composite].children:
        if mission.states[child].final is kind:
            return child
    return None


# ---------------------------------------------------------------------------------- DOT
def _dot_str(text: str) -> str:
    """A DOT double-quoted string: backslashes and quotes escaped, newlines as ``\\n``."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _html(text: str) -> str:
    """Text inside a DOT HTML-like label."""
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def _wrap(text: str, width: int = _LABEL_WIDTH) -> str:
    return "\n".join(textwrap.wrap(text, width, break_long_words=False,
                                   break_on_hyphens=False)) or text


def _attrs(items: Mapping[str, str]) -> str:
    return "[" + ", ".join(f"{k}={v}" for k, v in items.items()) + "]"


class _Dot:
    def __init__(self, mission: ir.Mission, overlay: RunOverlay | None):
        self.m = mission
        self.ov = overlay
        self.lines: list[str] = []

    def emit(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)

    def visits(self, name: str) -> int | None:
        return None if self.ov is None else self.ov.visits.get(name, 0)

    # A node inside a composite's cluster that edges to and from the composite attach to.
    def head_node(self, name: str) -> str:
        return self.m.leaf_of(name)

    def tail_node(self, name: str, edge: Edge) -> str:
        state = self.m.states[name]
        if state.kind is not ir.StateKind.COMPOSITE or not state.children:
            return name
        pick: str | None = None
        if edge.outcome == ir.COMPOSITE_DONE:
            pick = _final_child(self.m, name, ir.FinalKind.SUCCESS)
        elif edge.outcome == ir.COMPOSITE_FAILED:
            pick = _final_child(self.m, name, ir.FinalKind.FAILURE)
        # Other edges leave from the initial child: clipped at the border, they start at the
        # cluster's side nearest it rather than seeming to leave one of the final children.
        return self.tail_node(pick or state.initial or state.children[0], edge)

    def node(self, depth: int, name: str) -> None:
        state = self.m.states[name]
        visits = self.visits(name)
        rows = [f"<B>{_html(state.short_name)}</B>"]
        attrs: dict[str, str] = {}
        if state.kind is ir.StateKind.FINAL:
            success = state.final is ir.FinalKind.SUCCESS
            rows.append(f'<FONT POINT-SIZE="9">{"success" if success else "failure"}</FONT>')
            attrs.update(shape="doublecircle", margin='"0.02"',
                         fillcolor=_dot_str(SUCCESS_FILL if success else FAILURE_FILL),
                         color=_dot_str(EVENT_COLOR if success else RECOVERY_COLOR))
        elif state.behavior is not None:
            rows.append(f'<FONT POINT-SIZE="9" COLOR="#546e7a">{_html(state.behavior)}</FONT>')
        if name == self.m.safe_state:
            rows.append('<FONT POINT-SIZE="8">safe state</FONT>')
        if visits is not None:
            rows.append(f'<FONT POINT-SIZE="9">{_visit_text(visits)}</FONT>')
            if visits:
                attrs["penwidth"] = "2.5"
            else:
                attrs.update(fontcolor=_dot_str(UNVISITED_COLOR), fillcolor='"white"',
                             color=_dot_str(UNVISITED_COLOR))
        attrs = {"label": "<" + "<BR/>".join(rows) + ">", **attrs}
        if state.description:
            attrs["tooltip"] = _dot_str(state.description)
        self.emit(depth, f"{_dot_str(name)} {_attrs(attrs)};")

    def start(self, depth: int, scope: str, target: str) -> None:
        point = _dot_str(f"{scope}#start")
        self.emit(depth, f"{point} [shape=point, width=0.15, label=\"\", "
                         f"color={_dot_str(PLAIN_COLOR)}, fillcolor={_dot_str(PLAIN_COLOR)}];")
        attrs = {"arrowsize": "0.7"}
        head = self.m.states[target]
        if head.kind is ir.StateKind.COMPOSITE:
            attrs["lhead"] = _dot_str(f"cluster_{target}")
        self.emit(depth, f"{point} -> {_dot_str(self.head_node(target))} {_attrs(attrs)};")

    def scope(self, depth: int, parent: str | None) -> None:
        for name in _children(self.m, parent):
            state = self.m.states[name]
            if state.kind is ir.StateKind.COMPOSITE:
                self.cluster(depth, state)
            else:
                self.node(depth, name)

    def cluster(self, depth: int, state: ir.State) -> None:
        self.emit(depth, f"subgraph {_dot_str('cluster_' + state.name)} {{")
        rows = [f"<B>{_html(state.short_name)}</B>"]
        used = _used_file(self.m, state)
        if used is not None:
            rows.append(f'<FONT POINT-SIZE="9" COLOR="#546e7a">use {_html(used)}</FONT>')
        visits = self.visits(state.name)
        color = PLAIN_COLOR
        if visits is not None:
            rows.append(f'<FONT POINT-SIZE="9">{_visit_text(visits)}</FONT>')
            if not visits:
                color = UNVISITED_COLOR
        inner = depth + 1
        self.emit(inner, f"label=<{'<BR/>'.join(rows)}>;")
        self.emit(inner, f'style="rounded"; color={_dot_str(color)}; '
                         f'penwidth={"2.5" if visits else "1.2"};')
        if state.description:
            self.emit(inner, f"tooltip={_dot_str(state.description)};")
        if state.initial is not None:
            self.start(inner, state.name, state.initial)
        if state.history is not None:  # S27: the history pseudo-state, H (shallow) or H*
            mark = "H*" if state.history is ir.HistoryKind.DEEP else "H"
            tip = _dot_str(f"{state.history.value} history")
            self.emit(inner, f"{_dot_str(_history_node(state.name))} [shape=circle, "
                             f"fixedsize=true, width=0.32, label={_dot_str(mark)}, "
                             f"fillcolor=\"white\", tooltip={tip}];")
        self.scope(inner, state.name)
        self.emit(depth, "}")

    def ends(self, e: Edge) -> tuple[str, str]:
        head = _history_node(e.target) if e.history else self.head_node(e.target)
        return self.tail_node(e.source, e), head

    def back_edges(self, all_edges: list[Edge]) -> set[str]:
        """Edges that go back against the flow from the initial state (found depth first, in
        document order): drawn with ``constraint=false`` so that loops, recovery edges above
        all, do not turn the ranking upside down."""
        out: dict[str, list[tuple[str, str]]] = {}
        for e in all_edges:
            tail, head = self.ends(e)
            out.setdefault(tail, []).append((e.id, head))
        back: set[str] = set()
        done: set[str] = set()
        for root in [self.head_node(self.m.initial), *self.m.states]:
            if root in done:
                continue
            stack: list[tuple[str, int]] = [(root, 0)]
            on_stack = {root}
            while stack:
                node, i = stack.pop()
                succ = out.get(node, [])
                if i < len(succ):
                    stack.append((node, i + 1))
                    eid, head = succ[i]
                    if head in on_stack:
                        back.add(eid)
                    elif head not in done:
                        stack.append((head, 0))
                        on_stack.add(head)
                else:
                    on_stack.discard(node)
                    done.add(node)
        return back

    def edge(self, e: Edge, back: bool) -> None:
        states = self.m.states
        tail, head = self.ends(e)
        attrs: dict[str, str] = {}
        if back:
            attrs["constraint"] = "false"
        src_composite = states[e.source].kind is ir.StateKind.COMPOSITE
        dst_composite = states[e.target].kind is ir.StateKind.COMPOSITE
        # Clip at a cluster's border only when the other end lies outside that cluster.
        if src_composite and not _is_within(head, e.source):
            attrs["ltail"] = _dot_str(f"cluster_{e.source}")
        if dst_composite and not e.history and not _is_within(tail, e.target):
            attrs["lhead"] = _dot_str(f"cluster_{e.target}")
        label = _wrap(e.label)
        if _is_within(e.source, e.target) and e.source != e.target or \
                (src_composite and e.source == e.target):
            label = f"{label}\n(restarts {states[e.target].short_name})".strip()
        color = RECOVERY_COLOR if e.recovery else EVENT_COLOR if e.user_event else PLAIN_COLOR
        style: list[str] = []
        if e.give_up:
            style.append("dotted")
        taken = None if self.ov is None else self.ov.taken.get(e.id, 0)
        if taken is not None and (taken or e.recovery):
            label = f"{label}\n{_times(taken)}".strip()
            if taken:
                attrs["penwidth"] = "3"
            else:
                style.append("dashed")
        if style:
            attrs["style"] = _dot_str(",".join(style))
        attrs.update(color=_dot_str(color), fontcolor=_dot_str(color))
        if label:
            # An edge clipped at a cluster's border gets an external label: dot places it by
            # the visible part of the edge, where a plain label would sit inside the cluster.
            key = "xlabel" if "ltail" in attrs or "lhead" in attrs else "label"
            attrs = {key: _dot_str(label), **attrs}
        if e.description:
            attrs["tooltip"] = _dot_str(e.description)
        self.emit(1, f"{_dot_str(tail)} -> {_dot_str(head)} {_attrs(attrs)};")

    def legend(self) -> None:
        rows = ['<TR><TD ALIGN="LEFT"><B>Interrupts</B> (checked first, in every state but '
                'the exceptions)</TD></TR>']
        for line in legend_lines(self.m, self.ov):
            wrapped = textwrap.wrap(line, 72, break_long_words=False,
                                    break_on_hyphens=False) or [line]
            text = _LEFT_BREAK.join(_html(w) for w in wrapped)
            rows.append(f'<TR><TD ALIGN="LEFT" BALIGN="LEFT">{text}</TD></TR>')
        key = (f'<FONT COLOR="{EVENT_COLOR}">green: operator event</FONT>   '
               f'<FONT COLOR="{RECOVERY_COLOR}">red: recovery</FONT>   '
               'dotted: retries used up')
        rows.append(f'<TR><TD ALIGN="LEFT"><FONT POINT-SIZE="9">{key}</FONT></TD></TR>')
        if self.ov is not None:
            rows.append('<TR><TD ALIGN="LEFT"><FONT POINT-SIZE="9">run: bold edges were taken, '
                        'dashed recovery edges never; gray states never visited</FONT></TD></TR>')
        table = ('<<TABLE BORDER="0" CELLBORDER="0" CELLSPACING="1" CELLPADDING="1">'
                 + "".join(rows) + "</TABLE>>")
        legend = _dot_str("#legend")
        self.emit(1, f"{legend} [shape=note, fillcolor={_dot_str(LEGEND_FILL)}, "
                     f"color={_dot_str(INTERRUPT_COLOR)}, label={table}];")
        targets: dict[tuple[str, bool], list[str]] = {}
        for it in self.m.interrupts:
            targets.setdefault((it.target, it.history), []).append(str(it.index + 1))
        for (target, history), numbers in targets.items():
            attrs = {"label": _dot_str(", ".join(numbers)), "style": '"dashed"',
                     "color": _dot_str(INTERRUPT_COLOR), "fontcolor": _dot_str(INTERRUPT_COLOR),
                     "arrowsize": "0.7"}
            if history:
                head = _history_node(target)
            else:
                head = self.head_node(target)
                if self.m.states[target].kind is ir.StateKind.COMPOSITE:
                    attrs["lhead"] = _dot_str(f"cluster_{target}")
            self.emit(1, f"{legend} -> {_dot_str(head)} {_attrs(attrs)};")

    def render(self) -> str:
        m = self.m
        title = f"<B>{_html(m.name)}</B>"
        if self.ov is not None:
            outcome = self.ov.outcome or "unfinished"
            title += (f'<BR/><FONT POINT-SIZE="10">run: {_html(outcome)}, '
                      f"{self.ov.transitions} transitions</FONT>")
        self.emit(0, f"// {m.name}: drawn by missionlang graph (docs/graph.md)")
        self.emit(0, f"digraph {_dot_str(m.name)} {{")
        self.emit(1, f"graph [compound=true, rankdir=TB, fontname=\"Helvetica\", fontsize=13, "
                     f"labelloc=t, nodesep=0.35, ranksep=0.45, forcelabels=true, "
                     f"label=<{title}>];")
        self.emit(1, f"node [shape=box, style=\"rounded,filled\", "
                     f"fillcolor={_dot_str(STATE_FILL)}, color={_dot_str(PLAIN_COLOR)}, "
                     "fontname=\"Helvetica\", fontsize=11];")
        self.emit(1, f"edge [fontname=\"Helvetica\", fontsize=9, color={_dot_str(PLAIN_COLOR)}];")
        self.start(1, "", m.initial)
        self.scope(1, None)
        all_edges = edges(m)
        back = self.back_edges(all_edges)
        for e in all_edges:
            self.edge(e, e.id in back)
        self.legend()
        self.emit(0, "}")
        return "\n".join(self.lines) + "\n"


def _history_node(name: str) -> str:
    return f"{name}#history"


def _visit_text(n: int) -> str:
    return f"visited {n}×" if n else "never visited"


def to_dot(mission: ir.Mission, overlay: RunOverlay | None = None) -> str:
    """The mission as a Graphviz digraph (text ending in a newline)."""
    return _Dot(mission, overlay).render()


# ---------------------------------------------------------------------------------- Mermaid
_MERMAID_WORDS = frozenset({"state", "note", "end", "direction", "class", "classDef", "click",
                            "style", "as", "left", "right", "of", "hide", "scale", "accTitle",
                            "accDescr", "TB", "BT", "LR", "RL", "stateDiagram"})


def _mermaid_text(text: str, *, quoted: bool = False) -> str:
    """Label text safe on a stateDiagram-v2 line: no ``;`` (Mermaid ends a statement there),
    no newline, no ``<`` that an HTML label would open a tag with, and in a quoted state label
    no ``"``. Mermaid's ``#code;`` entities are not decoded in state diagrams, so characters
    are replaced, not encoded."""
    text = text.replace(";", ",").replace("\n", " ").replace("\r", " ")
    text = re.sub(r"<(?=[A-Za-z/!?])", "< ", text)
    return text.replace('"', "'") if quoted else text


class _Mermaid:
    def __init__(self, mission: ir.Mission, overlay: RunOverlay | None):
        self.m = mission
        self.ov = overlay
        self.lines: list[str] = []
        self.ids = _mermaid_ids(mission.states)

    def emit(self, depth: int, text: str) -> None:
        self.lines.append("    " * depth + text)

    def declare(self, depth: int, name: str) -> None:
        state = self.m.states[name]
        sid = self.ids[name]
        notes = []
        if state.kind is ir.StateKind.FINAL:
            notes.append("success" if state.final is ir.FinalKind.SUCCESS else "failure")
        elif state.behavior is not None:
            notes.append(f"behavior {state.behavior}")
        used = _used_file(self.m, state)
        if used is not None:
            notes.append(f"use {used}")
        if name == self.m.safe_state:
            notes.append("safe state")
        if state.history is not None:
            notes.append(f"{state.history.value} history")
        if self.ov is not None:
            notes.append(_visit_text(self.ov.visits.get(name, 0)))
        title = state.short_name
        if state.kind is ir.StateKind.COMPOSITE and notes:
            # A composite (a group) takes only a label, no description lines.
            title, notes = f"{title} ({', '.join(notes)})", []
        self.emit(depth, f'state "{_mermaid_text(title, quoted=True)}" as {sid}')
        for note in notes:
            self.emit(depth, f"{sid} : {_mermaid_text(note)}")

    def scope(self, depth: int, parent: str | None, lifted: Mapping[str | None, list[str]]
              ) -> None:
        initial = self.m.initial if parent is None else self.m.states[parent].initial
        names = _children(self.m, parent)
        for name in names:
            self.declare(depth, name)
        if initial is not None:
            # The mission's initial may be nested (outer.inner): start at its top-level state.
            top = next(a for a in reversed(self.m.ancestors(initial))
                       if self.m.states[a].parent == parent)
            self.emit(depth, f"[*] --> {self.ids[top]}")
        for name in names:
            state = self.m.states[name]
            if state.kind is ir.StateKind.COMPOSITE:
                self.emit(depth, f"state {self.ids[name]} {{")
                self.scope(depth + 1, name, lifted)
                self.emit(depth, "}")
        for line in lifted.get(parent, ()):
            self.emit(depth, line)
        for name in names:
            if self.m.states[name].kind is ir.StateKind.FINAL:
                self.emit(depth, f"{self.ids[name]} --> [*]")

    def edge_line(self, e: Edge) -> tuple[str | None, str]:
        """The scope an edge is written in, and its line. Mermaid cannot draw an edge between
        states of different composites, so such an edge is drawn between their ancestors that
        are siblings, and the label names the real ends."""
        states = self.m.states
        src_chain = list(reversed(self.m.ancestors(e.source)))
        dst_chain = list(reversed(self.m.ancestors(e.target)))
        common = 0
        while common < min(len(src_chain), len(dst_chain)) - 1 and \
                src_chain[common] == dst_chain[common]:
            common += 1
        scope = src_chain[common - 1] if common else None
        a, b = src_chain[common], dst_chain[common]
        if e.source == e.target or _is_within(e.source, e.target):
            # To its own state or an ancestor: a loop on the state that is left and re-entered.
            a = b = e.target
            scope = states[e.target].parent
        parts = []
        if e.recovery:
            parts.append("recovery:")
        elif e.give_up:
            parts.append("give up:")
        if e.user_event:
            parts.append("event")
        parts.append(e.label)
        if e.history:  # Mermaid has no history pseudo-state: the label says it
            parts.append(f"to {states[e.target].short_name}.history")
        if (a, b) != (e.source, e.target):
            parts.append(f"({states[e.source].short_name} → {states[e.target].short_name})")
        taken = None if self.ov is None else self.ov.taken.get(e.id, 0)
        if taken is not None and (taken or e.recovery):
            parts.append(_times(taken))
        label = " ".join(p for p in parts if p)
        return scope, f"{self.ids[a]} --> {self.ids[b]} : {_mermaid_text(label)}"

    def render(self) -> str:
        m = self.m
        lifted: dict[str | None, list[str]] = {}
        for e in edges(m):
            scope, line = self.edge_line(e)
            lifted.setdefault(scope, []).append(line)
        title = m.name
        if self.ov is not None:
            title += f" (run: {self.ov.outcome or 'unfinished'}, {self.ov.transitions} transitions)"
        self.emit(0, "---")
        self.emit(0, f"title: {json.dumps(title, ensure_ascii=False)}")
        self.emit(0, "---")
        self.emit(0, "stateDiagram-v2")
        self.emit(1, f"%% {m.name}: drawn by missionlang graph (docs/graph.md)")
        self.emit(1, f"classDef success fill:{SUCCESS_FILL},stroke:{EVENT_COLOR},stroke-width:2px")
        self.emit(1, f"classDef failure fill:{FAILURE_FILL},stroke:{RECOVERY_COLOR},"
                     "stroke-width:2px")
        if self.ov is not None:
            self.emit(1, "classDef visited stroke-width:3px")
            self.emit(1, f"classDef unvisited color:{UNVISITED_COLOR},stroke:{UNVISITED_COLOR}")
        self.scope(1, None, lifted)
        anchor = m.safe_state or (m.interrupts[0].target if m.interrupts else m.initial)
        top = m.ancestors(anchor)[-1]
        self.emit(1, f"note right of {self.ids[top]}")
        self.emit(2, "Interrupts, checked first in every state but the exceptions:")
        for line in legend_lines(m, self.ov):
            self.emit(2, _mermaid_text(line))
        self.emit(1, "end note")
        classes: dict[str, list[str]] = {}
        for name, state in m.states.items():
            if state.kind is ir.StateKind.FINAL:
                kind = "success" if state.final is ir.FinalKind.SUCCESS else "failure"
                classes.setdefault(kind, []).append(self.ids[name])
            elif self.ov is not None and state.kind is ir.StateKind.SIMPLE:
                kind = "visited" if self.ov.visits.get(name, 0) else "unvisited"
                classes.setdefault(kind, []).append(self.ids[name])
        for kind in ("success", "failure", "visited", "unvisited"):
            if kind in classes:
                self.emit(1, f"class {','.join(classes[kind])} {kind}")
        return "\n".join(self.lines) + "\n"


def _mermaid_ids(names: Iterable[str]) -> dict[str, str]:
    """Mermaid ids for qualified names: dots become ``__``; a clash or a keyword gets a
    suffix, given in document order so the ids are stable."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in names:
        base = name.replace(".", "__")
        sid, n = base, 1
        while sid in used or sid in _MERMAID_WORDS:
            n += 1
            sid = f"{base}_{n}"
        used.add(sid)
        out[name] = sid
    return out


def to_mermaid(mission: ir.Mission, overlay: RunOverlay | None = None) -> str:
    """The mission as a Mermaid ``stateDiagram-v2`` (renders in GitHub Markdown)."""
    return _Mermaid(mission, overlay).render()


# ---------------------------------------------------------------------------------- dot program
def find_dot() -> str | None:
    """The graphviz ``dot`` program on PATH, or None."""
    return shutil.which("dot")


def render_with_dot(dot_text: str, fmt: str, *, timeout_s: float = 60.0) -> bytes:
    """Run ``dot -T<fmt>`` on the text and return the image; a one-line :class:`GraphError` when
    ``dot`` is missing or fails."""
    if fmt not in IMAGE_FORMATS:
        raise ValueError(f"not an image format: {fmt}")
    exe = find_dot()
    if exe is None:
        raise GraphError(f"--format {fmt} needs the graphviz 'dot' program, which is not on "
                         f"PATH; {DOT_INSTALL_HINT}; or use --format dot or mermaid")
    try:
        proc = subprocess.run([exe, f"-T{fmt}"], input=dot_text.encode("utf-8"),
                              capture_output=True, timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        raise GraphError(f"'dot -T{fmt}' did not finish within {timeout_s:g} s") from None
    except OSError as exc:
        raise GraphError(f"cannot run '{exe}': {exc.strerror}") from None
    if proc.returncode != 0:
        err = proc.stderr.decode("utf-8", "replace").strip().splitlines()
        first = err[0] if err else f"exit code {proc.returncode}"
        raise GraphError(f"'dot -T{fmt}' failed: {first}")
    return proc.stdout
