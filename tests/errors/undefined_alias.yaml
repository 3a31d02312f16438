missionlang: 1
name: alias
initial: idle
states:
  idle:
    transitions:
      - after: *timeout
        to: finished
  finished:
    final: success
