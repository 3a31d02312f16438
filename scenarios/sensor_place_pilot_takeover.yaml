# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_pilot_takeover
description: >
  The pilot flips the switch to manual on the way to the wall and back to SDK 3 s later: the
  interrupt hands the vehicle to the pilot (who brakes it and holds its height), and once the
  switch is back with the vehicle in the air the mission flies home and lands.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 3 s, fault: pilot_takeover, until: 6 s}
expect:
  - {state: manual_control, within: [3 s, 3.1 s]}
  - {signal: pose.z, min: 1.2, within: [3 s, 7 s]}
  - {state: going_home, within: [6.9 s, 7.5 s]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
