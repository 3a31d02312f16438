# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_package_dropped
description: >
  The magnet lets go of the first package on the climb away from the table (a grip_lost
  fault): it falls back onto the table, the switch opens, and after 500 ms the recovery edge
  of reaching_post_pick_waypoint starts the pick again. The package is picked a second time
  and every package still ends on its slot.
mission: ../missions/pick_place.yaml
adapter: sim
until: 200 s
timeline:
  - {at: 14 s, fault: grip_lost}
expect:
  - {state: reaching_post_pick_waypoint, within: [12 s, 13 s]}
  - {state: reset_visual_servoing, within: [14.4 s, 15 s]}
  - {state: pick, within: [20 s, 30 s]}
  - {state: place, within: [40 s, 55 s]}
  - {final_state: done}
