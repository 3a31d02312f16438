missionlang: 1
name: dash
initial: idle
states:
  idle:
    transitions:
      - after: 5 s
        to: pre-pick
  pre-pick:
    final: success
