# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: sensor_place_press_timeout
description: >
  Pressing cannot make contact in time (a 2 s press timeout, shorter than a press takes): each
  timeout backs off to pre_place and presses again; when the retries are used up the vehicle
  lets go, backs away, flies home and lands without having placed the sensor.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {press_timeout: 2 s, retries: 2}
until: 60 s
expect:
  - {state: place, within: [6.5 s, 7 s]}
  - {state: place, within: [11 s, 12 s]}
  - {state: place, within: [15.5 s, 18 s]}
  - {state: checking, never: true}
  - {state: post_place, within: [17.5 s, 20 s]}
  - {final_state: landed_without_sensor}
