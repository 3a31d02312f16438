missionlang: 1
name: initial_no_states
initial: idle
states:
  idle:
    initial: waiting
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
