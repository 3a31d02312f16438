# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_operator_arm_commands
description: >
  While the pilot flies on the way to the wall, the operator switches the arm off and folds it:
  the fold ends 'unpowered' (nothing moves), the arm stays off, and when the pilot hands back
  the vehicle flies home with the sensor and lands, the placing not done.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 80 s
timeline:
  - {at: {entered: pre_place, plus: 1 s}, fault: pilot_takeover, for: 9 s}
  - {at: {entered: manual_control, plus: 2 s}, event: arm_power_off}
  - {at: {entered: manual_control, plus: 4 s}, event: fold_arm}
expect:
  - {state: manual_control.piloted, within: [{entered: pre_place, plus: 1 s}, {entered: pre_place, plus: 1.05 s}]}
  - {signal: arm.powered, max: 0, within: [{entered: manual_control, plus: 2.1 s}, 80 s]}
  - {state: manual_control.folding, within: [{entered: manual_control, plus: 4 s}, {entered: manual_control, plus: 4.05 s}]}
  # the switch is back at pre_place + 10 s and the hand-back waits 1 s of it
  - {state: going_home, within: [{entered: pre_place, plus: 11 s}, {entered: pre_place, plus: 11.1 s}]}
  - {active: manual_control, at: {entered: manual_control, plus: 8.5 s}}
  - {unhandled: true, never: true}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
