# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_abort_before_the_wall
description: >
  An abort on the way to the wall (pre_place) flies home with the sensor still held - letting
  go there would drop it - and lands; the run ends as a failure.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: pre_place, plus: 2 s}, event: abort}
expect:
  - {state: going_home, within: [{entered: pre_place, plus: 2 s}, {entered: pre_place, plus: 2.05 s}]}
  - {state: post_place, never: true}
  - {state: place, never: true}
  - {signal: gripper.engaged, min: 1, within: [{entered: going_home}, {entered: touchdown}]}
  - {final_state: landed_without_sensor}
  - {final: failure}
