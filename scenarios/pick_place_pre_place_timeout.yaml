# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_pre_place_timeout
description: >
  A steady push (6 N) holds the vehicle, package in hand, short of the pre-place pose with the
  slot in view: after 25 s the pre_place timeout sends it to hover and try again, and once the
  push is gone the package is placed.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 17.5 s, fault: external_force, with: {x: -6 N}, until: 43 s}
expect:
  - {state: pre_place, within: [17 s, 17.5 s]}
  - {state: hovering, within: [42 s, 42.5 s]}
  - {state: place, within: [43 s, 58 s]}
  - {state: reaching_post_place_waypoint, within: [45 s, 60 s]}
