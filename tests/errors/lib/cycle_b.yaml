# Not a case: a sub-mission target of tests/errors/*.yaml.
missionlang: 1
name: cycle_b
initial: inner
states:
  inner:
    use: cycle_a.yaml
    transitions:
      - outcome: done
        to: passed
  passed:
    final: success
