"""Transition coverage: which of a mission's transitions ran, recovery edges first (issue 7).

Owns :class:`Coverage`: the mission's edges (every transition by its id ``STATE#INDEX``, every
interrupt as ``interrupt#INDEX``, each a recovery edge or not), the ids that fired across any
number of runs (scenarios of ``missionlang test --coverage``, the trials of a campaign), and the
report: the recovery edges first (so a team sees the recovery paths no test exercised), then the
others, as text or JSON.

Imports the IR only; must not import the interpreter, runner, adapters or CLI.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from missionlang import ir

__all__ = ["Coverage", "Edge"]


@dataclass(frozen=True)
class Edge:
    id: str  # "STATE#INDEX" or "interrupt#INDEX", as TransitionRecord.transition
    source: str
    target: str
    label: str  # the trigger as written: "outcome 'lost'", "after 15 s", "interrupt"
    recovery: bool


def _label(t: ir.Transition) -> str:
    if t.trigger is ir.TriggerKind.EVENT:
        text = f"event '{t.event}'"
    elif t.trigger is ir.TriggerKind.OUTCOME:
        text = f"outcome '{t.outcome}'"
    elif t.trigger is ir.TriggerKind.AFTER:
        text = f"after {t.after_s:g} s"
    else:
        text = "when"
    if t.guard is not None:
        text += f" [{t.guard.text}]"
    return text


class Coverage:
    """The edges of ``mission`` and how often each fired."""

    def __init__(self, mission: ir.Mission):
        self.mission = mission
        edges = [Edge(t.id, t.source, t.target + ".history" * t.history, _label(t),
                      t.recovery) for t in mission.transitions()]
        edges += [Edge(f"interrupt#{i.index}", "*", i.target + ".history" * i.history,
                       f"interrupt [{i.guard.text if i.guard else i.event}]", True)
                  for i in mission.interrupts]
        self.edges = edges
        self.counts: Counter[str] = Counter()

    def record(self, transition_ids: Iterable[str]) -> None:
        """Count the fired transitions of one run (ids of built-in rules such as 'abort' or
        'unhandled_failure' are not edges of the mission and are ignored)."""
        known = {e.id for e in self.edges}
        self.counts.update(i for i in transition_ids if i in known)

    @property
    def recovery_edges(self) -> list[Edge]:
        return [e for e in self.edges if e.recovery]

    def covered(self, recovery: bool | None = None) -> tuple[int, int]:
        """(edges that fired, edges), of the recovery edges, the others, or all (None)."""
        chosen = [e for e in self.edges if recovery is None or e.recovery is recovery]
        return sum(self.counts[e.id] > 0 for e in chosen), len(chosen)

    def rows(self) -> list[Edge]:
        """Recovery edges first, then the others; within each, never-taken first."""
        return sorted(self.edges, key=lambda e: (not e.recovery, self.counts[e.id] > 0))

    def to_json(self) -> dict[str, Any]:
        rec, rec_n = self.covered(True)
        all_, all_n = self.covered()
        return {
            "mission": self.mission.name, "file": self.mission.file,
            "recovery_edges_covered": rec, "recovery_edges": rec_n,
            "edges_covered": all_, "edges": all_n,
            "edges_detail": [{"id": e.id, "from": e.source, "to": e.target, "trigger": e.label,
                              "recovery": e.recovery, "count": self.counts[e.id]}
                             for e in self.rows()],
        }

    def text(self) -> str:
        rec, rec_n = self.covered(True)
        all_, all_n = self.covered()
        lines = [f"coverage of {self.mission.name} ({self.mission.file}): recovery edges "
                 f"{rec}/{rec_n}, all edges {all_}/{all_n}"]
        for e in self.rows():
            count = self.counts[e.id]
            mark = "NEVER" if count == 0 else f"{count:>5}"
            kind = "recovery" if e.recovery else "        "
            lines.append(f"  {mark}  {kind}  {e.source} -> {e.target}  {e.label}  ({e.id})")
        return "\n".join(lines)
