# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_depth_lost
description: >
  The depth sensor returns nothing for 3 s on the way to the wall (a depth_lost fault): the
  surface goes unseen, pre_place gives up (lost) and the recovery edge goes back to tracking,
  which finds the region again once the points are back; the sensor is then placed.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: pre_place, plus: 1.5 s}, fault: depth_lost, for: 3 s}
expect:
  - {state: tracking, entered: true, within: [{entered: pre_place, plus: 1.5 s}, {entered: pre_place, plus: 4.5 s}]}
  - {state: pre_place, within: [{entered: pre_place, plus: 4.5 s}, {entered: pre_place, plus: 5.5 s}]}
  - {sequence: [tracking, pre_place, tracking, pre_place, place, checking, post_place]}
  - {final_state: done}
  - {final: success}
