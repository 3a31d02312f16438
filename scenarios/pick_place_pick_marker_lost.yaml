# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_pick_marker_lost
description: >
  The package's marker goes out of view while the vehicle pokes for the grip, before the
  magnet holds: the pick gives up (lost, after its 2 s), the recovery edge flies back over the
  table (reset_visual_servoing), looks again and picks the package once its marker is back.
mission: ../missions/pick_place.yaml
adapter: sim
until: 40 s
timeline:
  - {at: 9 s, fault: marker_lost, with: {marker: 11}, until: 13 s}
expect:
  - {state: pick, within: [8 s, 9 s]}
  - {state: reset_visual_servoing, within: [10.5 s, 11.5 s]}
  - {state: waiting_for_pick, within: [13 s, 20 s]}
  - {state: reaching_post_pick_waypoint, within: [16 s, 30 s]}
  - {state: place, within: [25 s, 40 s]}
