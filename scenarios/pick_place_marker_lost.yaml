# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_marker_lost
description: >
  The package's marker is lost while the vehicle servos to the pre-pick pose: the recovery edge
  goes back over the table (reset_visual_servoing), looks again (waiting_for_pick) and picks it
  once the marker is back.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 6 s, fault: marker_lost, with: {marker: 11}, until: 10 s}
expect:
  - {state: pre_pick, within: [5 s, 6 s]}
  - {state: reset_visual_servoing, within: [7 s, 8 s]}
  - {state: waiting_for_pick, within: [9 s, 30 s]}
  - {state: reaching_post_pick_waypoint, within: [12 s, 40 s]}
