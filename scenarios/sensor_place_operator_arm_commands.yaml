# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_operator_arm_commands
description: >
  While the pilot flies on the way to the wall, the operator switches the arm off and folds it:
  the fold ends 'unpowered' (nothing moves), the arm stays off, and when the pilot hands back
  the vehicle flies home with the sensor and lands, the placing not done.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 3 s, fault: pilot_takeover, until: 12 s}
  - {at: 5 s, event: arm_power_off}
  - {at: 7 s, event: fold_arm}
expect:
  - {state: manual_control.piloted, within: [3 s, 3.05 s]}
  - {signal: arm.powered, max: 0, within: [5.1 s, 60 s]}
  - {state: manual_control.folding, within: [7 s, 7.05 s]}
  - {state: going_home, within: [12.9 s, 13.5 s]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
