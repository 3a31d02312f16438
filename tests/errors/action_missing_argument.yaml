missionlang: 1
name: log_no_arg
initial: idle
states:
  idle:
    enter:
      - log
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
