# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_pre_pick_timeout
description: >
  A steady push (4 N, a snagged tether) holds the vehicle short of the pre-pick pose with the
  marker still in view: after 20 s the pre_pick timeout fires, the vehicle goes back over the
  table, and once the push is gone it picks the package.
mission: ../missions/pick_place.yaml
adapter: sim
until: 50 s
timeline:
  - {at: 6 s, fault: external_force, with: {x: -4 N}, until: 26 s}
expect:
  - {state: pre_pick, within: [5 s, 6 s]}
  - {state: reset_visual_servoing, within: [25.5 s, 26 s]}
  - {state: pick, within: [30 s, 45 s]}
  - {state: reaching_post_pick_waypoint, within: [35 s, 50 s]}
