# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_arm_power_at_the_wall
description: >
  The arm loses power while the sensor is pressed onto the wall (place): the mission-wide arm
  policy lets go of the sensor, backs away, flies home and lands, the placing unconfirmed.
  Before the policy, the mission looped place, checking and pre_place until its retries ran
  out, with a limp arm.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: place, plus: 2 s}, fault: arm_power_off}
expect:
  - {state: post_place, within: [{entered: place, plus: 2.3 s}, {entered: place, plus: 2.45 s}]}
  - {state: checking, never: true}
  - {state: pre_place, count: 1}
  - {sequence: [place, post_place, retreating, going_home, touchdown]}
  - {state: going_home, within: [{entered: post_place}, {entered: post_place, plus: 20 s}]}
  - {final_state: landed_without_sensor}
  - {final: failure}
