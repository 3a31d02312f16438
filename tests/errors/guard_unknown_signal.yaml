missionlang: 1
name: guard_signal
initial: idle
states:
  idle:
    transitions:
      - when: battery.percnt < 25 %
        to: finished
  finished:
    final: success
