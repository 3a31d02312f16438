# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_ground_phase
description: >
  As the original's machine, sensor_place starts landed with the motors off: here the pilot
  keeps the switch on manual for the first 4 s, so the vehicle waits on the ground; 1 s after
  the hand-over it takes off with the sensor held out on the stretched arm, places it, flies
  home and lands, motors off. Before, the mission started in the air. launch.airborne and
  touchdown.on_ground are entered and left within one tick (chained completions): the runner
  judges them on the full transition trace, where the old one compared the states active from
  tick to tick and said they were never entered.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 90 s
timeline:
  - {at: 0 s, fault: pilot_takeover, until: 4 s}
expect:
  - {active: landed, at: 4.9 s}
  - {signal: pose.z, max: 0.4, within: [0 s, {entered: launch}]}
  - {state: launch, within: [5 s, 5.1 s]}
  - {command: motors, value: arm, never: true, within: [0 s, {entered: launch}]}
  - {signal: arm.joint1, min: 1.45, max: 1.7, within: [{entered: launch}, {exited: launch}]}
  - {sequence: [landed, launch, tracking, pre_place, place, checking, post_place, retreating, going_home, touchdown, done]}
  - {state: launch.airborne, count: 1}
  - {state: touchdown.on_ground, count: 1, within: [{entered: touchdown}, 90 s]}
  - {state: manual_control, never: true}
  - {signal: autopilot.armed, max: 0, within: [{entered: done}, 90 s]}
  - {final_state: done}
  - {final: success}
