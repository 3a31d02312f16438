missionlang: 1
name: param_min
params:
  timeout: {default: 2 s, unit: s, min: 5 s, description: How long to wait.}
initial: idle
states:
  idle:
    transitions:
      - after: $timeout
        to: finished
  finished:
    final: success
