# Not a case: a sub-mission target of tests/errors/*.yaml.
missionlang: 1
name: checks
params:
  min_battery: 50 %
initial: battery
states:
  battery:
    transitions:
      - when: battery.percent >= $min_battery
        to: passed
      - after: 10 s
        to: failed
  passed:
    final: success
  failed:
    final: failure
