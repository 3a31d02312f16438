missionlang: 1
name: use_itself
initial: checks
states:
  checks:
    use: use_itself.yaml
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
