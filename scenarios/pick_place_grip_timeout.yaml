# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_grip_timeout
description: >
  The magnet fails every attach for a while: the pick pokes until its grip timeout, goes back
  over the table and tries again, and picks the package once the magnet works.
mission: ../missions/pick_place.yaml
adapter: sim
params: {grip_timeout: 8 s}
until: 80 s
timeline:
  - {at: 1 s, fault: grasp_fails, until: 20 s}
expect:
  - {state: pick, within: [8 s, 9 s]}
  - {state: reset_visual_servoing, within: [16 s, 17.5 s]}
  - {state: reaching_post_pick_waypoint, within: [20 s, 60 s]}
