missionlang: 1
name: guard_equals
initial: idle
states:
  idle:
    transitions:
      - when: camera.markers_visible = 0
        to: finished
  finished:
    final: success
