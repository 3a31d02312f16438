missionlang: 1
name: text_duration
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: two seconds}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
