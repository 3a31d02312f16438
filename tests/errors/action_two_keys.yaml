missionlang: 1
name: action_two_keys
initial: idle
states:
  idle:
    enter:
      - log: starting
        emit: go
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
