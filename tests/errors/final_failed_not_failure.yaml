missionlang: 1
name: final_failed
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: failed
