"""Scenario tests: a mission on a virtual clock, injected events, values, faults and
outcomes, and expectations judged on everything the run did.

The package keeps the file's model (``model``), loading and name resolution against the
compiled mission (``load``, schemas/scenario.schema.json), the run (``run``), the judging of
expectations (``judge``) and the reports (``report``) apart. A scenario runs in simulated time
as fast as the code allows. Imports the loader, schema, compiler, interpreter and adapter
registry; must not import the CLI. Reference: docs/scenarios.md.
"""

from missionlang.scenario.load import DEFAULT_UNTIL_S, load_scenario, scenario_schema
from missionlang.scenario.model import Expectation, Scenario, ScenarioResult, Step, TimeRef
from missionlang.scenario.report import junit_xml, result_json
from missionlang.scenario.run import Record, run_scenario

__all__ = ["DEFAULT_UNTIL_S", "Expectation", "Record", "Scenario", "ScenarioResult", "Step",
           "TimeRef", "junit_xml", "load_scenario", "result_json", "run_scenario",
           "scenario_schema"]
