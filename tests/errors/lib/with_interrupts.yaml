# Not a case: a sub-mission target of tests/errors/*.yaml.
missionlang: 1
name: with_interrupts
interrupts:
  - when: battery.percent < 25 %
    to: failed
initial: battery
states:
  battery:
    transitions:
      - when: battery.percent > 50 %
        to: passed
  passed:
    final: success
  failed:
    final: failure
