missionlang: 1
name: dup
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
  settling:
    final: failure
