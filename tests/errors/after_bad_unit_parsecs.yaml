missionlang: 1
name: parsecs
initial: idle
states:
  idle:
    transitions:
      - after: 5 parsecs
        to: finished
  finished:
    final: success
