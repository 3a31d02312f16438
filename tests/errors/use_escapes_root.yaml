missionlang: 1
name: use_escape
initial: checks
states:
  checks:
    use: ../../etc/passwd
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
