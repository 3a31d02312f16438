missionlang: 1
name: final_transitions
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
    transitions:
      - after: 1 s
        to: idle
