missionlang: 1
name: use_with
initial: checks
states:
  checks:
    use: lib/checks.yaml
    with: {min_batery: 60 %}
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
