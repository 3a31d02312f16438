missionlang: 1
name: guard_and
initial: idle
states:
  idle:
    transitions:
      - when: pose.z and autopilot.armed
        to: finished
  finished:
    final: success
