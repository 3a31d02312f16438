missionlang: 1
name: guard_paren
initial: idle
states:
  idle:
    transitions:
      - when: (pose.z > 1.5 m and arm.powered
        to: finished
  finished:
    final: success
