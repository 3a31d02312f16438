missionlang: 1
name: bad_outcome
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: finished
        to: finished
  finished:
    final: success
