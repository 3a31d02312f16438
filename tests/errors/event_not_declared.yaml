missionlang: 1
name: bad_event
events:
  go: operator says go
initial: idle
states:
  idle:
    transitions:
      - event: start
        to: finished
  finished:
    final: success
