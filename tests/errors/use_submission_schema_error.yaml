missionlang: 1
name: use_broken
initial: checks
states:
  checks:
    use: lib/broken_states.yaml
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
