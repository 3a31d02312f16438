# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: hover_land_no_takeoff_on_low_battery
description: >
  With the battery at 20 % on the ground the vehicle never takes off, and the run ends as a
  failure after the wait (aborted). Before, hover_land took off whatever the charge.
mission: ../missions/hover_land.yaml
adapter: sim
until: 70 s
timeline:
  - {at: 0 s, fault: battery_drop, with: {percent: 20 %}}
expect:
  - {state: arm_pre_takeoff_folding, never: true}
  - {state: taking_off, never: true}
  - {final_state: aborted}
  - {final: failure}
