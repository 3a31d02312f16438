missionlang: 1
name: use_missing
initial: checks
states:
  checks:
    use: lib/platform_check.yaml
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
