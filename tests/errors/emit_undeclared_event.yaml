missionlang: 1
name: emit
events:
  go: operator says go
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
        do:
          - emit: landed
  finished:
    final: success
