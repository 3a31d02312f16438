missionlang: 1
name: two_triggers
events:
  go: operator says go
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        event: go
        to: finished
  finished:
    final: success
