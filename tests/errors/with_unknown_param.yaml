missionlang: 1
name: unknown_param
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s, timeout: 5 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
