missionlang: 1
name: on_key
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - on: done
        to: finished
  finished:
    final: success
