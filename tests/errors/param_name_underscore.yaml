missionlang: 1
name: param_name_underscore
params:
  _timeout: 5 s
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
