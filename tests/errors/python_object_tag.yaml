missionlang: 1
name: tagged
initial: settling
states:
  settling:
    behavior: wait
    with: !!python/object/apply:os.system ["echo pwned"]
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
