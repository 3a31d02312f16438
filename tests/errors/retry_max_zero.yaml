missionlang: 1
name: retry_zero
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: idle
        retry: {max: 0, then: finished}
  finished:
    final: success
