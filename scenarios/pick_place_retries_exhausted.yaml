# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_retries_exhausted
description: >
  The magnet never holds: every pick times out and starts again, and after 'pick_retries'
  retries the vehicle gives up, lands, and the run ends unfinished instead of retrying for ever
  (the original retried without a bound).
mission: ../missions/pick_place.yaml
adapter: sim
params: {grip_timeout: 5 s, pick_retries: 2}
until: 120 s
timeline:
  - {at: 1 s, fault: grasp_fails, until: 120 s}
expect:
  - {state: reset_visual_servoing, within: [13 s, 15 s]}
  - {state: reaching_post_pick_waypoint, never: true}
  - {state: touchdown, within: [20 s, 80 s]}
  - {final_state: landed_unfinished}
