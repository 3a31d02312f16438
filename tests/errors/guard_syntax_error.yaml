missionlang: 1
name: guard_syntax
initial: idle
states:
  idle:
    transitions:
      - when: battery.percent < < 25
        to: finished
  finished:
    final: success
