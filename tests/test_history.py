"""History (S27) through the tool chain: the IR's history targets, the linter following every
state a history can enter, the graph's H nodes, a run log and its overlay, coverage, and the
shipped mission that uses it (waypoint_tour's pilot hand-back)."""

from __future__ import annotations

from pathlib import Path

from missionlang import graph as g
from missionlang import ir
from missionlang.compiler import compile_file, compile_text
from missionlang.lint import lint_mission

REPO = Path(__file__).resolve().parent.parent

LOOP_BACK = """\
missionlang: 1
name: loop_back
events: {{go: g, stop: s}}
initial: start
interrupts:
  - event: stop
    to: halted
states:
  start:
    transitions:
      - event: go
        to: work.two
  work:
    history: {kind}
    initial: one
    states:
      one: {{final: failure}}
      two:
        initial: a
        states:
          a:
            transitions:
              - event: go
                to: b
          b:
            transitions:
              - event: go
                to: won
          won: {{final: success}}
        transitions:
          - outcome: done
            to: won
      won: {{final: success}}
    transitions:
      - outcome: done
        to: finished
      - outcome: failed
        to: lost
  halted:
    transitions:
      - event: go
        to: {target}
  finished: {{final: success}}
  lost: {{final: failure}}
"""


def _compile(text: str) -> ir.Mission:
    result = compile_text(text, name="loop_back.yaml")
    assert result.mission is not None, [d.message for d in result.diagnostics]
    return result.mission


def test_history_leaves_are_the_default_and_every_state_it_can_remember() -> None:
    shallow = _compile(LOOP_BACK.format(kind="shallow", target="work.history"))
    assert shallow.states["work"].history is ir.HistoryKind.SHALLOW
    assert shallow.history_leaves("work") == ("work.one", "work.two.a", "work.won")
    deep = _compile(LOOP_BACK.format(kind="deep", target="work.history"))
    assert deep.history_leaves("work") == ("work.one", "work.two.a", "work.two.b",
                                           "work.two.won", "work.won")
    tr = deep.states["halted"].transitions[0]
    assert tr.target == "work" and tr.history


def test_lint_follows_what_a_history_can_enter() -> None:
    """A non-resume interrupt's path through 'work.history' can end in success (the history
    may hold 'two', entered from 'start'); to plain 'work' it cannot ('one' fails at once)."""
    def l013(target: str) -> list[str]:
        mission = _compile(LOOP_BACK.format(kind="shallow", target=target))
        return [d.message for d in lint_mission(mission) if d.code == "L013"]

    assert l013("work") == []
    found = l013("work.history")
    assert found and "interrupt 0" in found[0] and "finished" in found[0]


def test_graph_draws_the_history_pseudo_state() -> None:
    mission = _compile(LOOP_BACK.format(kind="deep", target="work.history"))
    dot = g.to_dot(mission)
    assert '"work#history" [shape=circle' in dot and 'label="H*"' in dot
    assert '"halted" -> "work#history"' in dot
    mermaid = g.to_mermaid(mission)
    assert "work (deep history)" in mermaid
    assert "halted --> work : event go to work.history" in mermaid


def test_a_run_through_history_logs_and_overlays(tmp_path: Path) -> None:
    """The shipped waypoint_tour with the pilot's hand-back: the run log's transitions go to
    the remembered leg, and the graph overlay and coverage read them."""
    from missionlang.adapters.sim import SimAdapter
    from missionlang.coverage import Coverage
    from missionlang.faults import Fault
    from missionlang.runlog import read_log
    from missionlang.runner import run_mission

    mission = compile_file(REPO / "missions" / "waypoint_tour.yaml").mission
    assert mission is not None
    adapter = SimAdapter(seed=0, rate_hz=mission.rate_hz, events=list(mission.events))
    adapter.schedule_faults([Fault("pilot_takeover", 10.0, 14.0, {})])
    log = tmp_path / "run.jsonl"
    summary = run_mission(mission, adapter, until_s=90.0, log_path=log, telemetry_hz=0.0)
    assert summary.final_state == "on_ground"
    moves = [(tr["from"], tr["to"]) for tr in summary.transitions]
    back = moves.index(("manual_control", "flight.touring"))
    assert moves[back - 1] == ("flight.touring", "manual_control")
    assert moves[back + 1] == ("flight.touring", "flight.returning")
    overlay = g.overlay_from_log(mission, read_log(log))
    assert overlay.taken["manual_control#0"] == 1
    assert overlay.visits["flight.touring"] == 2
    coverage = Coverage(mission)
    coverage.record(tr["transition"] for tr in summary.transitions)
    assert coverage.counts["manual_control#0"] == 1
    row = next(e for e in coverage.edges if e.id == "manual_control#0")
    assert row.target == "flight.history"
