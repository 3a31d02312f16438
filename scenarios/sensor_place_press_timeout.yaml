# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_press_timeout
description: >
  Pressing cannot make contact in time (a 2 s press timeout, shorter than a press takes): each
  timeout backs off to pre_place and presses again; when the retries are used up the vehicle
  lets go, backs away, flies home and lands without having placed the sensor.
mission: ../missions/sensor_place.yaml
adapter: sim
params: {press_timeout: 2 s, retries: 2}
until: 80 s
expect:
  - {state: pre_place, within: [{entered: place, plus: 2 s}, {entered: place, plus: 2.05 s}]}
  - {state: place, count: 3}
  - {state: checking, never: true}
  - {state: post_place, within: [{entered: place, entry: 3, plus: 2 s}, {entered: place, entry: 3, plus: 2.05 s}]}
  - {final_state: landed_without_sensor}
