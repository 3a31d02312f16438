missionlang: 1
name: behavior_states
initial: checks
states:
  checks:
    behavior: wait
    initial: passed
    states:
      passed:
        final: success
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
