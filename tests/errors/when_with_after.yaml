missionlang: 1
name: when_after
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        when: battery.percent > 50 %
        to: finished
  finished:
    final: success
