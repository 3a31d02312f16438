# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_low_battery
description: >
  The battery drops to 20 % on the way to the wall: the mission-wide interrupt sends the
  vehicle home, still holding the sensor, and it lands there without having placed it.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 3 s, fault: battery_drop, with: {percent: 20}}
expect:
  - {state: going_home, within: [3 s, 3.1 s]}
  - {state: place, never: true}
  - {final_state: landed_without_sensor}
