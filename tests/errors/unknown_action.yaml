missionlang: 1
name: bad_action
initial: idle
states:
  idle:
    enter:
      - beep
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
