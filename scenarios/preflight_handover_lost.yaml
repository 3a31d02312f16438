# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: preflight_handover_lost
description: >
  The pilot takes the RC back twice during the checks; the recovery edge returns to the handover
  wait and its retry bound ends the checklist on the third loss.
mission: ../missions/preflight.yaml
until: 60 s
signals:
  camera.markers_visible: 0
timeline:
  - {at: 3 s, set: {autopilot.sdk_mode: false}, until: 4 s}
  - {at: 8 s, set: {autopilot.sdk_mode: false}, until: 9 s}
  - {at: 13 s, set: {autopilot.sdk_mode: false}, until: 14 s}
expect:
  - state: waiting_for_handover
    within: [3 s, 3.1 s]
  - state: waiting_for_handover
    within: [8 s, 8.1 s]
  - state: aborted
    within: [13 s, 13.1 s]
  - final: failure
