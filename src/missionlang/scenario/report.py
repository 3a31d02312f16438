"""Scenario results as JUnit XML and as JSON records."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from missionlang.scenario.model import ScenarioResult


def junit_xml(results: Sequence[ScenarioResult]) -> str:
    import xml.etree.ElementTree as ET

    suite = ET.Element("testsuite", name="missionlang", tests=str(len(results)),
                       failures=str(sum(not r.passed for r in results)),
                       time=f"{sum(r.wall_time_s for r in results):.3f}")
    for r in results:
        case = ET.SubElement(suite, "testcase", classname=Path(r.file).stem, name=r.name,
                             time=f"{r.wall_time_s:.3f}")
        if not r.passed:
            failure = ET.SubElement(case, "failure", message=r.failures[0])
            failure.text = "\n".join(r.failures)
    return ET.tostring(suite, encoding="unicode")


def result_json(r: ScenarioResult) -> dict[str, Any]:
    return {
        "name": r.name, "file": r.file, "passed": r.passed, "failures": r.failures,
        "notes": r.notes,
        "outcome": r.outcome, "final_state": r.final_state, "sim_time_s": r.sim_time_s,
        "wall_time_s": r.wall_time_s, "ticks": r.ticks, "expectations": r.expectations,
        "transitions": [{"t": t, "from": a, "to": b, "trigger": trig}
                        for t, a, b, trig in r.trace],
    }
