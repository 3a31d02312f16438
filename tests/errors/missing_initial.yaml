missionlang: 1
name: no_initial
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
