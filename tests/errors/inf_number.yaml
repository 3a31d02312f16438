missionlang: 1
name: inf
initial: idle
states:
  idle:
    transitions:
      - after: .inf
        to: finished
  finished:
    final: success
