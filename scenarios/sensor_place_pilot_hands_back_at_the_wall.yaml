# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_pilot_hands_back_at_the_wall
description: >
  The pilot takes over during the adhesion check and hands back 2 s later: the mission lets go
  of the sensor and backs away (post_place, retreating) before it flies home, so the gripper is
  open when the vehicle leaves the wall. Before, manual_control went straight to going_home and
  the vehicle landed 2 m out with the gripper still engaged.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 70 s
timeline:
  - {at: 12.5 s, fault: pilot_takeover, until: 14.5 s}
expect:
  - {state: checking, within: [11.5 s, 12.5 s]}
  - {state: manual_control, within: [12.5 s, 12.6 s]}
  - {state: post_place, within: [15 s, 16 s]}
  - {state: retreating, within: [15 s, 22 s]}
  - {signal: gripper.engaged, max: 0, within: [25 s, 70 s]}
  - {final: failure}
