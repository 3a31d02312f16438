# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_abort_at_the_wall
description: >
  An abort while the sensor is pressed onto the wall lets go of it and backs away before the
  vehicle flies home, and the run ends as a failure. Before, the built-in abort went straight
  to going_home (the safe state) with the gripper still on the sensor.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 9 s, event: abort}
expect:
  - {state: place, within: [6 s, 9 s]}
  - {state: post_place, within: [9 s, 9.05 s]}
  - {state: retreating, within: [9 s, 15 s]}
  - {signal: gripper.engaged, max: 0, within: [15 s, 60 s]}
  - {final_state: landed_without_sensor}
  - {final: failure}
