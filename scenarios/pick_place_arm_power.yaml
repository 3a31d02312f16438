# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_arm_power
description: >
  The arm loses power on the way to the shelf: the mission-wide policy drops to hovering and the
  magnet lets go; when the power comes back the vehicle goes on with the next package.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 18 s, fault: arm_power_off, until: 24 s}
expect:
  - {state: pre_place, within: [16 s, 18 s]}
  - {state: hovering, within: [18.2 s, 18.5 s]}
  - {state: waiting_for_pick, within: [24 s, 30 s]}
