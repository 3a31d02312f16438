# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_takeoff_on_command
description: >
  With autonomous off (as --events and --interactive run it) the vehicle waits landed for the
  operator's takeoff, then places the sensor and lands.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {autonomous: false}
until: 90 s
timeline:
  - {at: 6 s, event: takeoff}
expect:
  - {active: landed, at: 5.9 s}
  - {state: launch, within: [6 s, 6.05 s]}
  - {unhandled: true, never: true}
  - {sequence: [landed, launch, tracking, pre_place, place, checking, post_place, going_home, touchdown, done]}
  - {final_state: done}
