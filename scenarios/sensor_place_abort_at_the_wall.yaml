# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_abort_at_the_wall
description: >
  An abort while the sensor is pressed onto the wall lets go of it and backs away before the
  vehicle flies home, and the run ends as a failure. Before, the built-in abort went straight
  to going_home (the safe state) with the gripper still on the sensor. The abort's time is
  relative to the press's start, so the test holds wherever take-off and the approach end.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: place, plus: 2 s}, event: abort}
expect:
  - {sequence: [landed, launch, tracking, pre_place, place, post_place, retreating, going_home, touchdown, landed_without_sensor]}
  - {state: post_place, within: [{entered: place, plus: 2 s}, {entered: place, plus: 2.05 s}]}
  - {state: checking, never: true}
  - {state: retreating, within: [{entered: post_place}, {entered: post_place, plus: 6 s}]}
  - {signal: gripper.engaged, max: 0, within: [{entered: retreating}, 80 s]}
  - {final_state: landed_without_sensor}
  - {final: failure}
