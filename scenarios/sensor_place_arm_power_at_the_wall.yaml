# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_arm_power_at_the_wall
description: >
  The arm loses power while the sensor is pressed onto the wall (place): the mission-wide arm
  policy lets go of the sensor, backs away, flies home and lands, the placing unconfirmed.
  Before the policy, the mission looped place, checking and pre_place until its retries ran
  out, with a limp arm.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 9 s, fault: arm_power_off}
expect:
  - {state: place, within: [6 s, 9 s]}
  - {state: post_place, within: [9.3 s, 9.45 s]}
  - {state: checking, never: true}
  - {state: pre_place, within: [9.3 s, 60 s], never: true}
  - {state: going_home, within: [9.5 s, 30 s]}
  - {final_state: landed_without_sensor}
  - {final: failure}
