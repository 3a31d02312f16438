missionlang: 1
name: after_length
initial: idle
states:
  idle:
    transitions:
      - after: 5 m
        to: finished
  finished:
    final: success
