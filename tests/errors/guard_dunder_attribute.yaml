missionlang: 1
name: guard_dunder
initial: idle
states:
  idle:
    transitions:
      - when: pose.__class__
        to: finished
  finished:
    final: success
