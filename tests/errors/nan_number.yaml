missionlang: 1
name: nan
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: .nan}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
