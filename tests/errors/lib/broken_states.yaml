# Not a case: a sub-mission target of tests/errors/*.yaml.
missionlang: 1
name: broken_states
initial: battery
states:
  battery:
    transitions:
      - when: battery.percent > 50 %
        goto: passed
  passed:
    final: success
