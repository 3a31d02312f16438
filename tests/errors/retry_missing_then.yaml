missionlang: 1
name: retry_then_missing
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: idle
        retry: {max: 3}
  finished:
    final: success
