# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_arm_power_after_place
description: >
  The arm loses power for 1 s just after the first package is put down: it sags under its own
  weight and comes back bent elbow-down. Hovering climbs clear of the table and shelf and folds
  it in joint space (clearing_for_refold, refolding_arm)
  before it takes the pick pose again, so the next packages are carried and placed with the
  elbow up. Before, the Cartesian controller kept the sagged branch and the third package,
  released 35 degrees askew, fell off the top board while the run reported done (fault matrix).
mission: ../missions/pick_place.yaml
adapter: sim
until: 180 s
timeline:
  - {at: {entered: reaching_post_place_waypoint, plus: 0.2 s}, fault: arm_power_off, until: {entered: reaching_post_place_waypoint, plus: 1.2 s}}
expect:
  - {state: hovering, within: [{entered: reaching_post_place_waypoint, plus: 0.4 s}, {entered: reaching_post_place_waypoint, plus: 0.7 s}]}
  - {sequence: [reaching_post_place_waypoint, hovering, clearing_for_refold, refolding_arm, hovering, waiting_for_pick]}
  - {state: refolding_arm, count: 1}
  - {signal: arm.joint2, max: -0.1, within: [{entered: waiting_for_pick, entry: 2}, {entered: going_home}]}
  - {final_state: done}
  - {final: success}
