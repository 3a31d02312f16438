missionlang: 1
name: composite
initial: checks
states:
  checks:
    states:
      battery:
        transitions:
          - when: battery.percent > 50 %
            to: passed
      passed:
        final: success
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
