missionlang: 1
name: guard_unit_name
initial: idle
states:
  idle:
    transitions:
      - when: pose.z > 2 meters
        to: finished
  finished:
    final: success
