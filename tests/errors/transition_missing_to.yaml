missionlang: 1
name: no_to
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
  finished:
    final: success
