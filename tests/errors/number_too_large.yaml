missionlang: 1
name: number_too_large
initial: idle
states:
  idle:
    transitions:
      - after: 1e400
        to: finished
  finished:
    final: success
