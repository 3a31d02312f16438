missionlang: 1
name: composite_outcome
initial: checks
states:
  checks:
    initial: battery
    states:
      battery:
        transitions:
          - when: battery.percent > 50 %
            to: passed
      passed:
        final: success
    transitions:
      - outcome: reached
        to: finished
  finished:
    final: success
