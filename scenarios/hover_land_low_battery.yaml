# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: hover_land_low_battery
description: >
  The battery drops to 20 % while hovering: the vehicle lands at once and the run ends as a
  failure (landed_early), not in the planned landing's success.
mission: ../missions/hover_land.yaml
adapter: sim
until: 40 s
params: {hover_time: 10 s}
timeline:
  - {at: 8 s, fault: battery_drop, with: {percent: 20 %}}
expect:
  - {state: emergency_landing, within: [8 s, 8.05 s]}
  - {state: arm_pre_landing_folding, never: true}
  - {final_state: landed_early}
  - {final: failure}
