# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: preflight_cancelled
description: >
  The operator cancels the checklist while the checks run: the mission-wide cancel interrupt
  ends it in aborted, whatever state it was in; the checks never finish.
mission: ../missions/preflight.yaml
until: 30 s
timeline:
  - {at: 1.5 s, event: cancel}
expect:
  - {state: settling, within: [1 s, 1.2 s]}
  - {state: aborted, within: [1.5 s, 1.6 s]}
  - {state: ready, never: true}
  - {final: failure}
