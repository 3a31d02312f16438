missionlang: 1
name: retry_then
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: idle
        retry: {max: 3, then: finishd}
  finished:
    final: success
