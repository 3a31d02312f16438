# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_check_timeout
description: >
  The adhesion check cannot decide in time (a 1 s check timeout, shorter than a check takes):
  the sensor may be stuck on the wall, so the vehicle lets go of it and backs away, flies home
  and lands, the placing unconfirmed. Before, the timeout went back to pre_place with the
  sensor pressed on and still in the gripper: the arm pinned the vehicle to the wall, it hung
  there for pre_place's 25 s and, once it let go, pitched over into the wall.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {check_timeout: 1 s}
until: 90 s
expect:
  - {state: post_place, within: [{entered: checking, plus: 1 s}, {entered: checking, plus: 1.05 s}]}
  - {state: checking, count: 1}
  - {state: pre_place, count: 1}
  - {sequence: [checking, post_place, retreating, going_home, touchdown, landed_without_sensor]}
  - {signal: pose.pitch, min: -0.5, max: 0.5}
  - {signal: gripper.engaged, max: 0, within: [{entered: going_home}, 90 s]}
  - {state: done, never: true}
  - {final_state: landed_without_sensor}
