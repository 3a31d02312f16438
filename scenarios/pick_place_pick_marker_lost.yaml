# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_pick_marker_lost
description: >
  The package's marker goes out of view while the vehicle pokes for the grip, before the
  magnet holds: the pick gives up (lost, after its 2 s), the recovery edge flies back over the
  table (reset_visual_servoing), looks again and picks the package once its marker is back.
  The fault's time is relative to the pick's entry, so the test holds if take-off gets faster.
mission: ../missions/pick_place.yaml
adapter: sim
until: 40 s
timeline:
  - {at: {entered: pick, plus: 0.3 s}, fault: marker_lost, with: {marker: 11}, for: 4 s}
expect:
  - {state: pick, within: [8 s, 9 s]}
  - {state: reset_visual_servoing, within: [{entered: pick, plus: 2 s}, {entered: pick, plus: 2.4 s}]}
  - {state: pick, never: true, within: [{exited: pick}, {entered: pick, plus: 4.3 s}]}
  - {state: waiting_for_pick, within: [{entered: pick, plus: 4.3 s}, 20 s]}
  - {state: reaching_post_pick_waypoint, within: [16 s, 30 s]}
  - {state: place, within: [25 s, 40 s]}
