# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_pilot_hands_back_at_the_wall
description: >
  The pilot takes over during the adhesion check and hands back 2 s later: the mission lets go
  of the sensor and backs away (post_place, retreating) before it flies home, so the gripper is
  open when the vehicle leaves the wall. Before, manual_control went straight to going_home and
  the vehicle landed 2 m out with the gripper still engaged.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: checking, plus: 0.7 s}, fault: pilot_takeover, for: 2 s}
expect:
  - {state: manual_control, within: [{entered: checking, plus: 0.7 s}, {entered: checking, plus: 0.8 s}]}
  - {sequence: [checking, manual_control, post_place, retreating, going_home, touchdown]}
  - {state: post_place, within: [{exited: manual_control}, {exited: manual_control, plus: 0.1 s}]}
  - {signal: gripper.engaged, max: 0, within: [{entered: retreating}, 80 s]}
  - {final: failure}
