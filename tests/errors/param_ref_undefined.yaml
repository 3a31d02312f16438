missionlang: 1
name: undefined_param
params:
  settle: 500 ms
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: $settle_time}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
