# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_low_battery_at_the_wall
description: >
  The battery drops to 20 % while the sensor is pressed on the wall and being checked: the
  checking state's own low-battery edge lets go of the sensor and backs away (post_place,
  retreating) before the vehicle flies home and lands; it does not fly home tied to the wall.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 12.5 s, fault: battery_drop, with: {percent: 20}}
expect:
  - {state: checking, within: [11.5 s, 12 s]}
  - {state: post_place, within: [12.5 s, 13 s]}
  - {state: retreating, within: [13 s, 13.5 s]}
  - {state: going_home, within: [14 s, 17 s]}
  - {state: pre_place, never: true, within: [12 s, 60 s]}
  - {signal: pose.x, min: -0.1, max: 0.1, within: [29 s, 31 s]}
  - {final_state: landed_without_sensor}
