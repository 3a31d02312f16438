missionlang: 1
name: no_trigger
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - to: finished
  finished:
    final: success
