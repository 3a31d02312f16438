missionlang: 1
name: state_key
initial: settling
states:
  settling:
    behaviour: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
