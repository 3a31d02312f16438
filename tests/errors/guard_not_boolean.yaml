missionlang: 1
name: guard_number
initial: idle
states:
  idle:
    transitions:
      - when: battery.percent
        to: finished
  finished:
    final: success
