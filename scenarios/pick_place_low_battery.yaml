# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_low_battery
description: >
  The battery drops to 20 % (below min_battery, above critical_battery) while the vehicle
  carries a package to the shelf: it does not land where it is (over the table or at the
  shelf, the original only raised an Abort that nothing handled). It flies back over the
  take-off point, puts the package down on the clear ground beside it from low, climbs back
  and lands; the run ends as a failure.
mission: ../missions/pick_place.yaml
adapter: sim
until: 90 s
timeline:
  - {at: {entered: pre_place, plus: 1 s}, fault: battery_drop, with: {percent: 20 %}}
expect:
  - {state: low_battery_home.leaving, within: [{entered: pre_place, plus: 1 s}, {entered: pre_place, plus: 1.1 s}]}
  - {sequence: [low_battery_home.leaving, low_battery_home.setting_down, low_battery_home.clearing, touchdown.landing]}
  - {command: gripper, value: release, count: 1, within: [{entered: low_battery_home.setting_down}, {entered: low_battery_home.clearing}]}
  - {state: place, never: true}
  - {state: waiting_for_pick, within: [{entered: low_battery_home}, 90 s], never: true}
  - {signal: pose.x, max: 0.3, within: [{entered: touchdown.landing}, 90 s]}
  - {final_state: landed_low_battery}
  - {final: failure}
