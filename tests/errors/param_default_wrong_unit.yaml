missionlang: 1
name: param_unit
params:
  timeout: {default: 20 m, unit: s}
initial: idle
states:
  idle:
    transitions:
      - after: $timeout
        to: finished
  finished:
    final: success
