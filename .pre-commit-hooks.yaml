# pre-commit hooks for repositories that keep missionlang missions (docs/ci.md).
# By default they check YAML files under a folder named missions/; set `files:` in your
# .pre-commit-config.yaml to point them elsewhere.
- id: missionlang-validate
  name: missionlang validate
  description: Check mission and world files (YAML, schema, behaviors, params, guards, units).
  entry: missionlang validate --quiet
  language: python
  files: (^|/)missions/.*\.ya?ml$
  require_serial: true
- id: missionlang-lint
  name: missionlang lint
  description: Check that each mission's recovery story is complete (docs/lint-rules.md).
  entry: missionlang lint --strict --quiet
  language: python
  files: (^|/)missions/.*\.ya?ml$
  require_serial: true
