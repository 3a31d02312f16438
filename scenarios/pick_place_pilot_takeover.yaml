# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_pilot_takeover
description: >
  The pilot flips the switch to manual while the vehicle carries a package: manual_control at
  once; when the pilot hands back, hovering, and the mission goes on (it still holds the
  package, so it places it first).
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 14 s, fault: pilot_takeover, until: 18 s}
expect:
  - {state: manual_control, within: [14 s, 14.1 s]}
  - {state: hovering, within: [18.9 s, 19.5 s]}
  - {state: pre_place, within: [19.5 s, 21 s]}
