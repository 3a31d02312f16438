missionlang: 1
name: ambiguous
initial: pick
states:
  pick:
    initial: approach
    states:
      approach:
        transitions:
          - after: 5 s
            to: done
      done:
        final: success
    transitions:
      - outcome: done
        to: place
  place:
    initial: approach
    states:
      approach:
        transitions:
          - after: 5 s
            to: done
      done:
        final: success
    transitions:
      - outcome: done
        to: finished
  finished:
    final: success
safe_state: approach
