missionlang: 1
name: guard_open
initial: idle
states:
  idle:
    transitions:
      - when: open(1)
        to: finished
  finished:
    final: success
