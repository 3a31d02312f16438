missionlang: 1
name: negative_wait
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: -1 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
