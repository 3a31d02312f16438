missionlang: 1
name: guard_units
initial: idle
states:
  idle:
    transitions:
      - when: pose.z > 2 s
        to: finished
  finished:
    final: success
