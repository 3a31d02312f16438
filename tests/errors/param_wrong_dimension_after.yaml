missionlang: 1
name: param_dim
params:
  hover_height: 1.5 m
initial: idle
states:
  idle:
    transitions:
      - after: $hover_height
        to: finished
  finished:
    final: success
