# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: hover_land_abort
description: >
  An abort while hovering lands the vehicle where it is (emergency_landing, the safe state) and
  the run ends as a failure (landed_early). Before, the safe state was the planned landing,
  whose end is 'final: success': an aborted flight said success.
mission: ../missions/hover_land.yaml
adapter: sim
until: 40 s
params: {hover_time: 10 s}
timeline:
  - {at: 8 s, event: abort}
expect:
  - {state: hovering, within: [3 s, 8 s]}
  - {state: emergency_landing, within: [8 s, 8.05 s]}
  - {state: on_ground, never: true}
  - {final_state: landed_early}
  - {final: failure}
