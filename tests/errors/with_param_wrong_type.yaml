missionlang: 1
name: wrong_type
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: [1, 2]}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
