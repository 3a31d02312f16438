# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_check_timeout
description: >
  The adhesion check cannot decide in time (a 1 s check timeout, shorter than a check takes):
  the timeout goes back to pre_place to press again, but the sensor is stuck on the wall and
  the magnet still holds it, so the stand-off is out of reach; pre_place's own timeout lets go
  of the sensor and backs away before flying home.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {check_timeout: 1 s}
until: 90 s
expect:
  - {state: checking, within: [11.5 s, 12 s]}
  - {state: pre_place, within: [12.5 s, 13 s]}
  - {state: post_place, within: [37.5 s, 38 s]}
  - {final_state: landed_without_sensor}
