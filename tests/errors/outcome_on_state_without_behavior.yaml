missionlang: 1
name: no_behavior_outcome
initial: idle
states:
  idle:
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
