missionlang: 1
name: events_list
events: [go, cancel]
initial: idle
states:
  idle:
    transitions:
      - event: go
        to: finished
  finished:
    final: success
