missionlang: 1
name: guard_for
initial: idle
states:
  idle:
    transitions:
      - when: battery.percent < 25 % for 5 m
        to: finished
  finished:
    final: success
