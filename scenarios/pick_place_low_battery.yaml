# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_low_battery
description: >
  The battery drops to 20 % in the middle of the mission: the vehicle folds its arm and lands
  (the original only raised an Abort that nothing handled), and the run ends as a failure.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 20 s, fault: battery_drop, with: {percent: 20 %}}
expect:
  - {state: touchdown, within: [20 s, 20.1 s]}
  - {state: waiting_for_pick, within: [20.1 s, 60 s], never: true}
  - {final_state: landed_low_battery}
  - {final: failure}
