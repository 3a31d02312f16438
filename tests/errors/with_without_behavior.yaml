missionlang: 1
name: with_alone
initial: idle
states:
  idle:
    with: {duration: 2 s}
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
