missionlang: 1
name: wait_in_metres
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 m}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
