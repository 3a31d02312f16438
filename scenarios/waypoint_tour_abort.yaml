# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: waypoint_tour_abort
description: >
  An abort on the tour lands the vehicle where it is and the run ends as a failure
  (landed_early); before, it went to the planned landing and said success.
mission: ../missions/waypoint_tour.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 10 s, event: abort}
expect:
  - {state: emergency_landing, within: [10 s, 10.05 s]}
  - {state: on_ground, never: true}
  - {final_state: landed_early}
  - {final: failure}
