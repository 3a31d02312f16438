missionlang: 1
name: negative_after_param
params:
  timeout: -5 s
initial: idle
states:
  idle:
    transitions:
      - after: $timeout
        to: finished
  finished:
    final: success
