missionlang: 1
name: use_cycle
initial: checks
states:
  checks:
    use: lib/cycle_a.yaml
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
