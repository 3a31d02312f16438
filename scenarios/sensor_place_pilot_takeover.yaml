# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_pilot_takeover
description: >
  The pilot flips the switch to manual on the way to the wall and back to SDK 3 s later: the
  interrupt hands the vehicle to the pilot (who brakes it and holds its height), and once the
  switch is back with the vehicle in the air the mission flies home and lands.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: {entered: pre_place, plus: 2 s}, fault: pilot_takeover, for: 3 s}
expect:
  - {state: manual_control, within: [{entered: pre_place, plus: 2 s}, {entered: pre_place, plus: 2.1 s}]}
  - {signal: pose.z, min: 1.2, within: [{entered: manual_control}, {exited: manual_control}]}
  - {state: going_home, within: [{exited: manual_control}, {exited: manual_control, plus: 0.1 s}]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
