"""``missionlang graph``: DOT and Mermaid of every shipped mission, golden files, the run overlay,
the missing-``dot`` message and bad input.

The DOT of every shipped mission goes through the real graphviz ``dot -Tsvg``, with no warning
allowed. Where graphviz is not installed those renderings skip with the reason; in CI
(MISSIONLANG_REQUIRE_DOT set by .ci/run) a missing ``dot`` fails them (tests/_graphviz.py).
Mermaid cannot be rendered here, so its output is checked against the rules of
``stateDiagram-v2`` that a renderer enforces: an edge joins states of one block, a composite
(group) has a label only, no ``;`` in text, no ``<`` that opens an HTML tag.

Golden files live in tests/golden/<mission>.dot and .mmd; to rewrite them after a deliberate
change, run ``MISSIONLANG_REGEN_GOLDEN=1 pytest tests/test_graph.py`` and review the diff. Add a
mission to GOLDEN_MISSIONS to give it golden files.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from _graphviz import require_dot
from missionlang import graph as g
from missionlang import ir
from missionlang.cli.app import app
from missionlang.compiler import compile_file, compile_text
from missionlang.runlog import RunLogData, read_log

REPO = Path(__file__).resolve().parent.parent
MISSIONS = REPO / "missions"
GOLDEN = Path(__file__).resolve().parent / "golden"
REGEN = bool(os.environ.get("MISSIONLANG_REGEN_GOLDEN"))

# missions/<name>.yaml with tests/golden/<name>.dot and .mmd
GOLDEN_MISSIONS = ("preflight", "pick_place")


def _shipped() -> list[Path]:
    """Every mission in missions/ and the library files of missions/lib/ that compile on their
    own (worlds are not missions)."""
    files = sorted(MISSIONS.glob("*.yaml"))
    files += [p for p in sorted((MISSIONS / "lib").glob("*.yaml")) if compile_file(p).ok]
    return files


SHIPPED = _shipped()

TRICKY = """\
missionlang: 1
name: tricky
description: Nested composites, cross-boundary edges, restarts, keywords as names, quotes.
events:
  go: Operator says "go".
  pick: Pick.
initial: work.outer.inner_a
interrupts:
  - when: battery.percent < 20 and not in_state("work.note")
    to: state
    except: [state, end]
  - event: pick
    to: work
    except: [work, state, end]
states:
  work:
    initial: outer
    states:
      outer:
        initial: inner_a
        states:
          inner_a:
            behavior: wait
            with: {duration: 2 s}
            transitions:
              - outcome: done
                to: inner_b
              - event: go
                when: battery.percent<50
                to: note
                description: A "quoted" description; with a semicolon.
          inner_b:
            transitions:
              - after: 500 ms
                to: inner_b
              - when: pose.z > 1 m for 2 s
                to: work
                recovery: true
                retry: {max: 3, then: end}
              - after: 3 min
                to: done
          done:
            final: success
        transitions:
          - outcome: done
            to: outer
            recovery: true
            retry: {max: 1, then: state}
          - event: abort
            to: end
      note:
        transitions:
          - after: 1 h
            to: end
    transitions:
      - after: 90 s
        to: state
  state:
    final: failure
  end:
    final: success
"""


def _mission(path: Path) -> ir.Mission:
    result = compile_file(path)
    assert result.mission is not None, result.diagnostics
    return result.mission


def _tricky() -> ir.Mission:
    result = compile_text(TRICKY, name="tricky.yaml")
    assert result.mission is not None, result.diagnostics
    return result.mission


def _dot_svg(text: str) -> str:
    """Render with the real dot; fail on an error or any warning."""
    exe = require_dot()
    proc = subprocess.run([exe, "-Tsvg"], input=text.encode(), capture_output=True, timeout=60)
    stderr = proc.stderr.decode()
    assert proc.returncode == 0, stderr
    assert stderr == "", stderr  # no "Warning: ... tail is inside head cluster" and the like
    svg = proc.stdout.decode()
    assert "<svg" in svg
    return svg


def _flat(dot: str) -> str:
    """DOT text with the label line breaks (wrapping at word boundaries) as spaces."""
    return dot.replace("\\n", " ")


def _check_mermaid(text: str) -> None:
    """The stateDiagram-v2 rules a renderer enforces (see the module docstring)."""
    lines = text.splitlines()
    assert lines[0] == "---" and lines[1].startswith("title: ") and lines[2] == "---"
    assert lines[3] == "stateDiagram-v2"
    scopes: list[set[str]] = [set()]
    groups: set[str] = set()
    declared: set[str] = set()
    in_note = False
    for raw in lines[4:]:
        line = raw.strip()
        assert ";" not in line, line
        assert not re.search(r"<[A-Za-z/!?]", line), line
        if in_note:
            in_note = line != "end note"
            continue
        if not line or line.startswith("%%") or line.startswith("classDef "):
            continue
        if line.startswith("note "):
            m = re.fullmatch(r"note (?:left|right) of (\w+)", line)
            assert m and m.group(1) in scopes[0], line
            in_note = True
            continue
        m = re.fullmatch(r'state "([^"]*)" as (\w+)', line)
        if m:
            scopes[-1].add(m.group(2))
            declared.add(m.group(2))
            continue
        m = re.fullmatch(r"state (\w+) \{", line)
        if m:
            assert m.group(1) in scopes[-1], f"group {m.group(1)} not declared in its block"
            groups.add(m.group(1))
            scopes.append(set())
            continue
        if line == "}":
            scopes.pop()
            assert scopes, "unbalanced }"
            continue
        m = re.fullmatch(r"(\w+) : (.+)", line)
        if m:
            assert m.group(1) in scopes[-1], line
            assert m.group(1) not in groups, f"a group takes only a label: {line}"
            continue
        m = re.fullmatch(r"(\[\*\]|\w+) --> (\[\*\]|\w+)(?: : (.+))?", line)
        if m:
            for end in (m.group(1), m.group(2)):
                assert end == "[*]" or end in scopes[-1], f"{end} not in this block: {line}"
            continue
        m = re.fullmatch(r"class ([\w,]+) (\w+)", line)
        if m:
            assert all(i in declared for i in m.group(1).split(",")), line
            assert f"classDef {m.group(2)} " in text
            continue
        raise AssertionError(f"unexpected Mermaid line: {line!r}")
    assert len(scopes) == 1 and not in_note


# ------------------------------------------------------------------ every shipped mission
def test_shipped_missions_found() -> None:
    names = {p.name for p in SHIPPED}
    assert "preflight.yaml" in names and "platform_checks.yaml" in names
    assert not any("worlds" in p.parts for p in SHIPPED)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_dot_of_shipped_mission_renders(path: Path) -> None:
    mission = _mission(path)
    dot = g.to_dot(mission)
    for name in mission.states:  # every state is drawn, as a node or as a cluster
        assert f'"{name}"' in dot or f'"cluster_{name}"' in dot
    assert "Interrupts" in _dot_svg(dot)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_mermaid_of_shipped_mission_is_valid(path: Path) -> None:
    mission = _mission(path)
    text = g.to_mermaid(mission)
    _check_mermaid(text)
    finals = [s for s in mission.states.values() if s.kind is ir.StateKind.FINAL]
    assert text.count(" --> [*]") == len(finals)


# ------------------------------------------------------------------ golden files
@pytest.mark.parametrize("name", GOLDEN_MISSIONS)
@pytest.mark.parametrize("fmt,suffix", [("dot", ".dot"), ("mermaid", ".mmd")])
def test_golden(name: str, fmt: str, suffix: str, runner: CliRunner, in_repo: Path) -> None:
    result = runner.invoke(app, ["graph", f"missions/{name}.yaml", "--format", fmt])
    assert result.exit_code == 0, result.output
    expected = GOLDEN / f"{name}{suffix}"
    if REGEN:
        expected.write_text(result.stdout, encoding="utf-8")
    assert expected.exists(), f"no {expected.name}: run with MISSIONLANG_REGEN_GOLDEN=1"
    assert result.stdout == expected.read_text(encoding="utf-8")


def test_output_does_not_depend_on_the_working_directory(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)
    here = (g.to_dot(_mission(Path("missions/preflight.yaml"))),
            g.to_mermaid(_mission(Path("missions/preflight.yaml"))))
    monkeypatch.chdir(tmp_path)
    there = (g.to_dot(_mission(MISSIONS / "preflight.yaml")),
             g.to_mermaid(_mission(MISSIONS / "preflight.yaml")))
    assert here == there
    assert "use lib/platform_checks.yaml" in here[0]


# ------------------------------------------------------------------ what the picture says
def test_dot_draws_the_papers_colours_and_shapes() -> None:
    dot = g.to_dot(_mission(MISSIONS / "preflight.yaml"))
    edges = {line.split(" [")[0].strip(): line for line in dot.splitlines() if " -> " in line}
    go = edges['"waiting_for_go" -> "ready"']
    assert f'color="{g.EVENT_COLOR}"' in go and "go [battery.percent" in go
    recovery = [line for line in edges.values() if "retry ≤ 2" in _flat(line)]
    assert len(recovery) == 1 and f'color="{g.RECOVERY_COLOR}"' in recovery[0]
    assert 'ltail="cluster_checks"' in recovery[0]
    give_up = [line for line in edges.values() if "retries used up (max 2)" in _flat(line)]
    assert len(give_up) == 1 and 'style="dotted"' in give_up[0] and '"aborted"' in give_up[0]
    assert 'label="after 1 min"' in dot and 'label="after 5 min"' in dot
    assert "[autopilot.sdk_mode for 1 s]" in dot
    assert 'subgraph "cluster_checks" {' in dot
    assert '"#start" -> "waiting_for_handover"' in dot
    assert '"checks#start" -> "checks.battery"' in dot
    ready = next(line for line in dot.splitlines() if line.strip().startswith('"ready" ['))
    assert "doublecircle" in ready and "success" in ready
    aborted = next(line for line in dot.splitlines() if line.strip().startswith('"aborted" ['))
    assert "doublecircle" in aborted and "failure" in aborted and "safe state" in aborted
    assert ">wait</FONT>" in dot  # the behavior inside its state's node
    # The interrupt is drawn once: one legend line and one edge from the legend, not one per
    # state.
    assert dot.count("event cancel → aborted (except aborted, ready)") == 1
    assert [line for line in edges if line.startswith('"#legend"')] == [
        '"#legend" -> "aborted"']


def test_tricky_mission_escapes_and_nests() -> None:
    mission = _tricky()
    dot = g.to_dot(mission)
    assert 'subgraph "cluster_work.outer" {' in dot
    assert "in_state(&quot;work.note&quot;)" in dot  # HTML label escaping
    assert 'tooltip="A \\"quoted\\" description; with a semicolon."' in dot
    flat = _flat(dot)
    assert "(restarts work)" in flat and "(restarts outer)" in flat
    assert "retries used up (max 1)" in flat and "retries used up (max 3)" in flat
    # 'except: [work, ...]' is listed as written, not as every child of work.
    assert "event pick → work (except end, state, work)" in dot
    assert 'lhead="cluster_work"' in dot  # the interrupt to the composite work
    mermaid = g.to_mermaid(mission)
    _check_mermaid(mermaid)
    assert 'state "state" as state_2' in mermaid and 'state "end" as end_2' in mermaid
    assert "work__outer__inner_b --> work__outer__inner_b : after 500 ms" in mermaid
    # Across composites, the edge joins the ancestors that are siblings and names its ends.
    assert "work --> end_2 : after 1 h (note → end)" in mermaid
    assert "work__outer --> work__note : event go [battery.percent<50] (inner_a → note)" \
        in mermaid
    assert g.to_dot(mission) == dot and g.to_mermaid(mission) == mermaid  # deterministic
    _dot_svg(dot)


def test_mermaid_text_is_made_safe() -> None:
    assert g._mermaid_text('a;b <c x<=1 "q"') == "a,b < c x<=1 \"q\""
    assert g._mermaid_text('"q"', quoted=True) == "'q'"


def test_dot_strings_are_escaped() -> None:
    assert g._dot_str('a "b" \\ c\nd') == '"a \\"b\\" \\\\ c\\nd"'
    assert g._html('<a & "b">') == "&lt;a &amp; &quot;b&quot;&gt;"


@pytest.mark.parametrize("seconds,text", [(0, "0 s"), (0.2, "200 ms"), (1, "1 s"),
                                          (1.5, "1.5 s"), (60, "1 min"), (90, "90 s"),
                                          (300, "5 min"), (7200, "2 h")])
def test_format_duration(seconds: float, text: str) -> None:
    assert g.format_duration(seconds) == text


# ------------------------------------------------------------------ the run overlay
def _run(runner: CliRunner, log: Path, *extra: str) -> None:
    result = runner.invoke(app, ["run", str(MISSIONS / "preflight.yaml"), "--adapter",
                                 "kinematic", "--log", str(log), "--until", "20 s",
                                 "--quiet", *extra])
    assert log.exists(), result.output


def test_run_overlay(runner: CliRunner, tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    _run(runner, log)
    mission = _mission(MISSIONS / "preflight.yaml")
    ov = g.overlay_from_log(mission, read_log(log))
    assert ov.visits["waiting_for_handover"] == 1 and ov.visits["checks"] == 1
    assert ov.visits["checks.passed"] == 1 and "aborted" not in ov.visits
    assert ov.taken == {"waiting_for_handover#0": 1, "settling#0": 1, "checks.battery#0": 1,
                        "checks.arm_power#0": 1, "checks.camera#0": 1, "checks#0": 1}
    assert ov.outcome == "timeout" and ov.transitions == 6

    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run", str(log)])
    assert result.exit_code == 0, result.output
    dot = result.stdout
    lines = dot.splitlines()
    taken = next(x for x in lines if x.strip().startswith('"waiting_for_handover" -> "settling"'))
    assert "penwidth=3" in taken and "(taken 1×)" in taken
    recovery = next(x for x in lines if "retry ≤ 2" in _flat(x))
    assert 'style="dashed"' in recovery and "(never taken)" in recovery
    assert "penwidth" not in recovery
    untaken = next(x for x in lines if x.strip().startswith('"waiting_for_go" -> "aborted"'))
    assert "penwidth" not in untaken and "dashed" not in untaken  # not a recovery edge
    settling = next(x for x in lines if x.strip().startswith('"settling" ['))
    assert "visited 1×" in settling and "penwidth=2.5" in settling
    aborted = next(x for x in lines if x.strip().startswith('"aborted" ['))
    assert "never visited" in aborted
    assert "run: timeout, 6 transitions" in dot

    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run", str(log),
                                 "-f", "mermaid"])
    assert result.exit_code == 0, result.output
    mermaid = result.stdout
    _check_mermaid(mermaid)
    assert "settling : visited 1×" in mermaid and "aborted : never visited" in mermaid
    assert "waiting_for_handover --> settling : [autopilot.sdk_mode for 1 s] (taken 1×)" \
        in mermaid
    assert "recovery: [not autopilot.sdk_mode] retry ≤ 2 (never taken)" in mermaid
    assert "class aborted unvisited" not in mermaid  # finals keep their success/failure class
    _dot_svg(dot)


def test_run_overlay_counts_an_interrupt(runner: CliRunner, tmp_path: Path) -> None:
    events = tmp_path / "events.yaml"
    events.write_text("- {at: 0.5 s, event: cancel}\n", encoding="utf-8")
    log = tmp_path / "run.jsonl"
    _run(runner, log, "--events", str(events))
    mission = _mission(MISSIONS / "preflight.yaml")
    ov = g.overlay_from_log(mission, read_log(log))
    assert ov.interrupts == {0: 1} and ov.visits["aborted"] == 1 and ov.taken == {}
    assert "1. event cancel → aborted (except aborted, ready) (taken 1×)" in \
        g.legend_lines(mission, ov)


def _transition(t: float, src: str, dst: str, trigger: str, tid: str, *,
                exhausted: bool = False) -> dict[str, object]:
    return {"type": "transition", "t": t, "from": src, "to": dst, "trigger": trigger,
            "transition": tid, "event": None, "outcome": None, "recovery": False,
            "retry_exhausted": exhausted}


def test_overlay_counts_retries_restarts_and_builtins() -> None:
    """Re-entering a composite through a recovery edge, the retry's give-up edge, and the
    built-in abort, on a log written by hand in the run-log format."""
    mission = _mission(MISSIONS / "preflight.yaml")
    records = []
    t = 0.0
    for _ in range(3):
        records += [_transition(t + 1, "waiting_for_handover", "settling", "when",
                                "waiting_for_handover#0"),
                    _transition(t + 2, "settling", "checks.battery", "outcome", "settling#0")]
        t += 3
        last = t >= 9
        records.append(_transition(t, "checks.battery", "aborted" if last else
                                   "waiting_for_handover", "when", "checks#2", exhausted=last))
    log = RunLogData(Path("hand.jsonl"), {"type": "header", "mission_name": "preflight"},
                     records + [{"type": "end", "outcome": "failure"}])
    ov = g.overlay_from_log(mission, log)
    assert ov.taken["checks#2"] == 2 and ov.taken["checks#2!retry"] == 1
    assert ov.visits["waiting_for_handover"] == 3 and ov.visits["checks"] == 3
    assert ov.visits["checks.battery"] == 3 and ov.visits["aborted"] == 1
    assert ov.outcome == "failure"
    dot = g.to_dot(mission, ov)
    give_up = next(x for x in dot.splitlines() if "retries used up" in _flat(x))
    assert "penwidth=3" in give_up and "(taken 1×)" in give_up

    # The built-in abort to the safe state: counted in the legend's abort line.
    abort = RunLogData(Path("abort.jsonl"), {"type": "header", "mission_name": "preflight"},
                       [_transition(0.5, "waiting_for_handover", "aborted", "abort", "abort")])
    ov = g.overlay_from_log(mission, abort)
    assert ov.builtin == {"abort": 1} and ov.visits["aborted"] == 1
    assert g.legend_lines(mission, ov)[-1].endswith("(taken 1×)")


def test_overlay_of_a_log_that_does_not_fit() -> None:
    mission = _mission(MISSIONS / "preflight.yaml")
    header = {"type": "header", "mission_name": "preflight"}
    bad_state = RunLogData(Path("a.jsonl"), header, [
        _transition(1, "waiting_for_handover", "nowhere", "when", "waiting_for_handover#0")])
    with pytest.raises(g.GraphError, match="names state 'nowhere'"):
        g.overlay_from_log(mission, bad_state)
    bad_edge = RunLogData(Path("b.jsonl"), header, [
        _transition(1, "waiting_for_handover", "settling", "when", "waiting_for_handover#7")])
    with pytest.raises(g.GraphError, match="names transition 'waiting_for_handover#7'"):
        g.overlay_from_log(mission, bad_edge)
    wrong_target = RunLogData(Path("c.jsonl"), header, [
        _transition(1, "waiting_for_handover", "ready", "when", "waiting_for_handover#0")])
    with pytest.raises(g.GraphError, match="went to 'ready'"):
        g.overlay_from_log(mission, wrong_target)


def test_run_log_of_another_mission(runner: CliRunner, tmp_path: Path) -> None:
    other = tmp_path / "other.yaml"
    other.write_text("missionlang: 1\nname: other\ninitial: idle\nstates:\n"
                     "  idle:\n    transitions:\n      - after: 1 s\n        to: done\n"
                     "  done:\n    final: success\n", encoding="utf-8")
    log = tmp_path / "other.jsonl"
    runner.invoke(app, ["run", str(other), "--adapter", "kinematic", "--log", str(log),
                        "--quiet"])
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run", str(log)])
    assert result.exit_code == 1
    assert result.stdout == ""
    assert result.stderr == (f"missionlang graph: {log} is a run log of mission 'other', "
                             "not of 'preflight'\n")

    # Same name, other states: a stale log of an edited mission.
    other.write_text(other.read_text(encoding="utf-8").replace("name: other",
                                                               "name: preflight"))
    runner.invoke(app, ["run", str(other), "--adapter", "kinematic", "--log", str(log),
                        "--quiet"])
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run", str(log)])
    assert result.exit_code == 1
    assert result.stderr.count("\n") == 1 and "names state 'idle'" in result.stderr


def test_not_a_run_log(runner: CliRunner, tmp_path: Path) -> None:
    junk = tmp_path / "junk.jsonl"
    junk.write_text("hello\nworld\n", encoding="utf-8")
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run", str(junk)])
    assert result.exit_code == 1 and result.stderr.count("\n") == 1
    assert "not a JSON record" in result.stderr
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--run",
                                 str(tmp_path / "none.jsonl")])
    assert result.exit_code == 1
    assert result.stderr == f"missionlang graph: no such run log: {tmp_path / 'none.jsonl'}\n"


# ------------------------------------------------------------------ images and files
def _copy_preflight(tmp_path: Path) -> Path:
    shutil.copy(MISSIONS / "preflight.yaml", tmp_path / "preflight.yaml")
    (tmp_path / "lib").mkdir()
    shutil.copy(MISSIONS / "lib" / "platform_checks.yaml", tmp_path / "lib")
    return tmp_path / "preflight.yaml"


def test_svg_and_png(runner: CliRunner, tmp_path: Path) -> None:
    require_dot()
    mission = _copy_preflight(tmp_path)
    out = tmp_path / "out.svg"
    result = runner.invoke(app, ["graph", str(mission), "-f", "svg", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "<svg" in out.read_text(encoding="utf-8") and result.stdout == ""
    assert result.stderr == f"wrote {out}\n"
    # Format from the suffix of -o.
    result = runner.invoke(app, ["graph", str(mission), "-o", str(tmp_path / "out.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = runner.invoke(app, ["graph", str(mission), "-o", str(tmp_path / "out.mmd")])
    assert (tmp_path / "out.mmd").read_text(encoding="utf-8").startswith("---\ntitle:")
    # No -o: next to the mission, named after it.
    result = runner.invoke(app, ["graph", str(mission), "-f", "png"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "preflight.png").read_bytes()[:4] == b"\x89PNG"
    # -o - : the image on stdout.
    result = runner.invoke(app, ["graph", str(mission), "-f", "svg", "-o", "-"])
    assert result.exit_code == 0 and "<svg" in result.stdout
    # dot and mermaid go to stdout without -o.
    result = runner.invoke(app, ["graph", str(mission)])
    assert result.exit_code == 0 and result.stdout.startswith("// preflight")


def test_missing_dot_names_the_package(runner: CliRunner, tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(g.shutil, "which", lambda name: None)
    out = tmp_path / "x.svg"
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "-f", "svg",
                                 "-o", str(out)])
    assert result.exit_code == 1 and not out.exists()
    assert result.stderr.count("\n") == 1
    for words in ("'dot' program", "apt-get install graphviz", "brew install graphviz",
                  "conda install graphviz", "--format dot or mermaid"):
        assert words in result.stderr
    # dot and mermaid need no graphviz.
    assert runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml")]).exit_code == 0


def test_missing_dot_for_real(tmp_path: Path) -> None:
    """The installed command with a PATH that has no dot: one line, no traceback, exit 1."""
    env = {**os.environ, "PATH": "/nonexistent"}
    proc = subprocess.run([sys.executable, "-m", "missionlang", "graph",
                           str(MISSIONS / "preflight.yaml"), "-f", "png", "-o",
                           str(tmp_path / "x.png")], capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("missionlang graph: --format png needs the graphviz 'dot'")
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()


# ------------------------------------------------------------------ bad input
def test_missing_file(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(app, ["graph", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 1
    assert result.stderr == f"missionlang graph: no such file: {tmp_path / 'nope.yaml'}\n"
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "-o",
                                 str(tmp_path / "no" / "x.dot")])
    assert result.exit_code == 1 and "no such folder" in result.stderr


def test_mission_with_errors_prints_what_validate_prints(runner: CliRunner, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    monkeypatch.chdir(tmp_path)
    Path("bad.yaml").write_text("missionlang: 1\nname: bad\ninitial: idle\nstates:\n"
                                "  idle:\n    transitions:\n      - after: 1 s\n"
                                "        to: idel\n", encoding="utf-8")
    validate = runner.invoke(app, ["validate", "bad.yaml"])
    assert validate.exit_code == 1
    problems = validate.stdout.rsplit("1 problem in", 1)[0]
    assert "ML300" in problems
    result = runner.invoke(app, ["graph", "bad.yaml"])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr == problems + "missionlang graph: 1 problem in bad.yaml: no graph drawn\n"
    assert "Traceback" not in result.output


def test_set_reaches_the_labels(runner: CliRunner) -> None:
    result = runner.invoke(app, ["graph", str(MISSIONS / "preflight.yaml"), "--set",
                                 "handover_timeout=90 s"])
    assert result.exit_code == 0, result.output
    assert 'label="after 90 s"' in result.stdout


# ------------------------------------------------------------------ docs/graph.md is current
def test_docs_example_is_current(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = (REPO / "docs" / "graph.md").read_text(encoding="utf-8")
    yaml_block = re.search(r"```yaml\n(.*?)```", text, re.S)
    mermaid_block = re.search(r"```mermaid\n(.*?)```", text, re.S)
    assert yaml_block and mermaid_block
    result = compile_text(yaml_block.group(1), name="pause.yaml")
    assert result.mission is not None, result.diagnostics
    assert g.to_mermaid(result.mission) == mermaid_block.group(1)
    with monkeypatch.context() as patch:
        patch.setattr(g.shutil, "which", lambda name: None)
        with pytest.raises(g.GraphError) as info:
            g.render_with_dot("digraph {}", "png")
    assert f"missionlang graph: {info.value}\n" in text
    _dot_svg(g.to_dot(result.mission))
