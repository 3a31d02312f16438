# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: visual_servo_marker_never_seen
description: >
  The camera never sees a marker: nothing is selected, the vehicle flies back and lands, and
  the run ends as a failure (landed_early). Before, it landed in on_ground and said success
  without having held any goal.
mission: ../missions/visual_servo.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 0 s, fault: marker_lost, until: 60 s}
expect:
  - {state: holding, never: true}
  - {state: returning, within: [0 s, 30 s]}
  - {final_state: landed_early}
  - {final: failure}
