# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_arm_power_in_the_climb
description: >
  The arm loses power for 1 s during the take-off: the sensor arm sags, and nothing would
  stretch it again once the power is back, so the policy flies home with the sensor and
  lands. Before, launch was excepted from the policy: the mission went on to press with the
  arm sagged and the vehicle pitched over (found by the fault matrix).
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: launch.taking_off, plus: 0.2 s}, fault: arm_power_off, for: 1 s}
expect:
  - {state: going_home, within: [{entered: launch.taking_off, plus: 0.5 s}, {entered: launch.taking_off, plus: 0.6 s}]}
  - {state: place, never: true}
  - {signal: pose.pitch, min: -0.3, max: 0.3}
  - {final_state: landed_without_sensor}
  - {final: failure}
