missionlang: 1
name: guard_param_dim
params:
  timeout: 20 s
initial: idle
states:
  idle:
    transitions:
      - when: pose.z > $timeout
        to: finished
  finished:
    final: success
