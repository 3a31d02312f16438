missionlang: 1
name: use_interrupts
initial: checks
states:
  checks:
    use: lib/with_interrupts.yaml
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
