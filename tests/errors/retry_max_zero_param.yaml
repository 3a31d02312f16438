missionlang: 1
name: retry_zero_param
params:
  retries: 0
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: idle
        retry: {max: $retries, then: finished}
  finished:
    final: success
