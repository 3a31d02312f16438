missionlang: 1
name: yes_value
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finished
        recovery: yes
  finished:
    final: success
