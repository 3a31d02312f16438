# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: preflight_ready
description: The pilot hands over, every check passes, the operator says go.
mission: ../missions/preflight.yaml
until: 30 s
timeline:
  - at: 5 s
    event: go
expect:
  - state: settling
    within: [1 s, 1.2 s]
  - state: checks.camera
  - state: ready
    within: [5 s, 5.1 s]
  - state: aborted
    never: true
  - final: success
