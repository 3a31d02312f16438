missionlang: 1
name: merge_key
params:
  base: &base {duration: 2 s}
initial: settling
states:
  settling:
    behavior: wait
    with:
      <<: *base
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
