# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_critical_battery
description: >
  The battery drops to 10 %, below critical_battery: there is no charge to spare for the way
  back, so on its way back from the shelf the vehicle folds its arm and lands where it is; the
  run ends as a failure.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: returning, plus: 1 s}, fault: battery_drop, with: {percent: 10 %}}
expect:
  - {state: touchdown, within: [{entered: returning, plus: 1 s}, {entered: returning, plus: 1.1 s}]}
  - {state: low_battery_home, never: true}
  - {final_state: landed_low_battery}
  - {final: failure}
