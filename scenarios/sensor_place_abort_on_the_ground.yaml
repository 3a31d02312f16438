# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_abort_on_the_ground
description: >
  With autonomous off (as --events and --interactive run it) the vehicle stays landed until
  the operator's takeoff; an abort before it ends the run at once, nothing flown.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {autonomous: false}
until: 30 s
timeline:
  - {at: 8 s, event: abort}
expect:
  - {active: landed, at: 7.9 s}
  - {state: aborted, within: [8 s, 8.05 s]}
  - {state: launch, never: true}
  - {signal: pose.z, max: 0.4}
  - {command: motors, never: true}
  - {final_state: aborted}
  - {final: failure}
