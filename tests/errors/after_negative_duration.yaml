missionlang: 1
name: negative_after
initial: idle
states:
  idle:
    transitions:
      - after: -5 s
        to: finished
  finished:
    final: success
