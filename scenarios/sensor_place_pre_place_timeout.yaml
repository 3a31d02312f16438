# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_pre_place_timeout
description: >
  A steady push away from the wall (6 N) keeps the vehicle from its stand-off for 25 s:
  pre_place gives up and goes to post_place, which lets go of the sensor and backs away before
  the flight home, since a stand-off out of reach can also mean a sensor stuck on the wall that
  holds the vehicle there. Here the sensor falls to the floor; the vehicle lands without it.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: pre_place, plus: 0.5 s}, fault: external_force, with: {x: -6 N}, for: 29 s}
expect:
  - {state: post_place, within: [{entered: pre_place, plus: 25 s}, {entered: pre_place, plus: 25.05 s}]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
