# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_low_battery
description: >
  The battery drops to 20 % on the way to the wall: the mission-wide interrupt sends the
  vehicle home, still holding the sensor, and it lands there without having placed it.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: pre_place, plus: 2 s}, fault: battery_drop, with: {percent: 20}}
expect:
  - {state: going_home, within: [{entered: pre_place, plus: 2 s}, {entered: pre_place, plus: 2.1 s}]}
  - {state: place, never: true}
  - {signal: gripper.engaged, min: 1, within: [{entered: going_home}, {entered: touchdown}]}
  - {final_state: landed_without_sensor}
  - {final: failure}
