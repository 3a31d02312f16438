# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_pre_place_timeout
description: >
  A steady push away from the wall (6 N) keeps the vehicle from its stand-off for 25 s:
  pre_place gives up and goes to post_place, which lets go of the sensor and backs away before
  the flight home, since a stand-off out of reach can also mean a sensor stuck on the wall that
  holds the vehicle there. Here the sensor falls to the floor; the vehicle lands without it.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 1 s, fault: external_force, with: {x: -6 N}, until: 30 s}
expect:
  - {state: pre_place, within: [0.3 s, 0.5 s]}
  - {state: post_place, within: [25 s, 26 s]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
