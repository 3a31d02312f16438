# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: preflight_pilot_keeps_control
description: The pilot never flips the SDK switch; the checklist gives up after the handover timeout.
mission: ../missions/preflight.yaml
params: {handover_timeout: 10 s}
until: 30 s
signals:
  autopilot.sdk_mode: false
expect:
  - state: settling
    never: true
  - state: aborted
    within: [10 s, 10.1 s]
  - final: failure
