# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_depth_lost
description: >
  The depth sensor returns nothing for 3 s on the way to the wall (a depth_lost fault): the
  surface goes unseen, pre_place gives up (lost) and the recovery edge goes back to tracking,
  which finds the region again once the points are back; the sensor is then placed.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 2 s, fault: depth_lost, until: 5 s}
expect:
  - {state: pre_place, within: [0.3 s, 0.5 s]}
  - {state: tracking, within: [3 s, 4.5 s]}
  - {state: pre_place, within: [5 s, 6 s]}
  - {state: checking, within: [10 s, 30 s]}
  - {final_state: done}
