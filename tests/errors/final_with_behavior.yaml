missionlang: 1
name: final_with_behavior
initial: settling
states:
  settling:
    behavior: wait
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
    behavior: wait
