missionlang: 1
name: target_key
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        target: finished
  finished:
    final: success
