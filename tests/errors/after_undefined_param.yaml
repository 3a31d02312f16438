missionlang: 1
name: after_undefined
params:
  timeout: 20 s
initial: idle
states:
  idle:
    transitions:
      - after: $timout
        to: finished
  finished:
    final: success
