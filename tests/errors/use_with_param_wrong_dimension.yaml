missionlang: 1
name: use_with_dim
initial: checks
states:
  checks:
    use: lib/checks.yaml
    with: {min_battery: 60 s}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
