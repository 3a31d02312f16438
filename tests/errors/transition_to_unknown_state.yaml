missionlang: 1
name: bad_target
initial: settling
states:
  settling:
    behavior: wait
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: finshed
  finished:
    final: success
