missionlang: 1
name: guard_in_state
initial: idle
states:
  idle:
    transitions:
      - when: in_state(hoverin)
        to: finished
  finished:
    final: success
