# Not a case: a sub-mission target of tests/errors/*.yaml.
missionlang: 1
name: cycle_a
initial: inner
states:
  inner:
    use: cycle_b.yaml
    transitions:
      - outcome: done
        to: passed
  passed:
    final: success
