missionlang: 1
name: bad_initial
initial: setling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
