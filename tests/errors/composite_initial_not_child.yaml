missionlang: 1
name: composite_child
initial: checks
states:
  checks:
    initial: batery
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
