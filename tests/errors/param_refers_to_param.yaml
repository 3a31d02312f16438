missionlang: 1
name: param_param
params:
  timeout: 20 s
  long_timeout: $timeout
initial: idle
states:
  idle:
    transitions:
      - after: $long_timeout
        to: finished
  finished:
    final: success
