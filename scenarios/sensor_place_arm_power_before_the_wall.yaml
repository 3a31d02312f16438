# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_arm_power_before_the_wall
description: >
  The arm loses power on the way to the wall (pre_place): nothing can be pressed, so the
  vehicle flies home with the sensor still held and lands, the placing not done.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: pre_place, plus: 2 s}, fault: arm_power_off}
expect:
  - {state: going_home, within: [{entered: pre_place, plus: 2.3 s}, {entered: pre_place, plus: 2.45 s}]}
  - {state: place, never: true}
  - {state: post_place, never: true}
  - {final_state: landed_without_sensor}
  - {final: failure}
