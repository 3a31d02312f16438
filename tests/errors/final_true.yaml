missionlang: 1
name: final_true
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: true
