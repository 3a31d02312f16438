# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_operator_arm_commands
description: >
  While the pilot flies (manual_control), the operator folds the arm at a right angle, switches
  it off and on again, and folds it: each command is taken (the original's manual-control arm
  commands), and the mission goes on when the pilot hands back.
mission: ../missions/pick_place.yaml
adapter: sim
until: 45 s
timeline:
  - {at: 5 s, fault: pilot_takeover, until: 30 s}
  - {at: 7 s, event: fold_arm_right_angle}
  - {at: 12 s, event: arm_power_off}
  - {at: 18 s, event: arm_power_on}
  - {at: 20 s, event: fold_arm}
expect:
  - {state: manual_control, within: [5 s, 5.05 s]}
  - {state: manual_control.folding_right_angle, within: [7 s, 7.05 s]}
  - {signal: arm.powered, max: 0, within: [12.1 s, 17.9 s]}
  - {signal: arm.powered, min: 1, within: [18.1 s, 29 s]}
  - {state: manual_control.folding, within: [20 s, 20.05 s]}
  - {signal: arm.joint2, max: -2.9, within: [28 s, 29.9 s]}
  - {state: landed, within: [5 s, 45 s], never: true}
  - {state: hovering, within: [30.9 s, 31.5 s]}
