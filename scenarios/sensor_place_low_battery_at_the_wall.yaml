# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_low_battery_at_the_wall
description: >
  The battery drops to 20 % while the sensor is pressed on the wall and being checked: the
  checking state's own low-battery edge lets go of the sensor and backs away (post_place,
  retreating) before the vehicle flies home and lands; it does not fly home tied to the wall.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: checking, plus: 0.7 s}, fault: battery_drop, with: {percent: 20}}
expect:
  - {state: post_place, within: [{entered: checking, plus: 0.7 s}, {entered: checking, plus: 0.8 s}]}
  - {state: retreating, within: [{entered: post_place}, {entered: post_place, plus: 1 s}]}
  - {state: going_home, within: [{entered: retreating}, {entered: retreating, plus: 4 s}]}
  - {state: pre_place, count: 1}
  - {signal: gripper.engaged, max: 0, within: [{entered: retreating}, 80 s]}
  - {signal: pose.x, min: -0.1, max: 0.1, within: [{entered: touchdown}, {entered: touchdown, plus: 1 s}]}
  - {final_state: landed_without_sensor}
  - {final: failure}
