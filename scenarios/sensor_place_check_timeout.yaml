# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_check_timeout
description: >
  The adhesion check cannot decide in time (a 1 s check timeout, shorter than a check takes):
  each timeout goes back to pre_place and presses again; when the retries are used up the
  vehicle lets go of the sensor, backs away, flies home and lands, the placing unconfirmed.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {check_timeout: 1 s}
until: 90 s
expect:
  - {state: checking, within: [11.5 s, 12 s]}
  - {state: pre_place, within: [12.5 s, 13 s]}
  - {state: checking, within: [20 s, 40 s]}
  - {state: post_place, within: [40 s, 55 s]}
  - {state: done, never: true}
  - {final_state: landed_without_sensor}
