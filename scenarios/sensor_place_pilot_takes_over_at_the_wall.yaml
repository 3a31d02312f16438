# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_pilot_takes_over_at_the_wall
description: >
  The pilot takes over during the adhesion check for 10 s (seed 2). The mission lets go of the
  sensor as the pilot takes over, so the pilot flies a free vehicle; the sensor stays on the
  wall, and after the hand-back the vehicle backs away, flies home and lands without it.
  Before, the gripper kept holding the stuck sensor through the take-over and it pulled the
  vehicle over into the wall under the pilot (pitch 90 deg; the fault matrix on seed 2).
mission: ../missions/sensor_place.yaml
adapter: sim
seed: 2
until: 90 s
timeline:
  - {at: {entered: checking, plus: 0.2 s}, fault: pilot_takeover, for: 10 s}
expect:
  - {command: gripper, value: release, count: 1, within: [{entered: manual_control}, {entered: manual_control, plus: 0.1 s}]}
  - {signal: pose.pitch, max: 0.5, within: [{entered: manual_control}, {entered: touchdown}]}
  - {sequence: [checking, manual_control, post_place, retreating, going_home, touchdown]}
  - {final_state: landed_without_sensor}
