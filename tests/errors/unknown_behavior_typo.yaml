missionlang: 1
name: typo_behavior
initial: settling
states:
  settling:
    behavior: wiat
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
