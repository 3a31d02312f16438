# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_place_marker_lost
description: >
  The slot's label goes out of view as the placing starts, while a steady push (3 N) slows the
  approach: the placing gives up (lost) on its way in, the recovery edge goes back to
  pre_place, which waits there and places the package once the label is back.
mission: ../missions/pick_place.yaml
adapter: sim
until: 45 s
timeline:
  - {at: 20.84 s, fault: marker_lost, with: {marker: 21}, until: 27 s}
  - {at: 20.84 s, fault: external_force, with: {x: -3 N}, until: 24 s}
expect:
  - {state: place, within: [20.5 s, 21 s]}
  - {state: pre_place, within: [23 s, 24 s]}
  - {state: reaching_post_place_waypoint, within: [30 s, 40 s]}
