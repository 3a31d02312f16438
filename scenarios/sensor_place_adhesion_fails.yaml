# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_adhesion_fails
description: >
  The adhesive never sticks: each check finds the sensor detached and goes back to pre_place to
  press it on again; after 'retries' attempts the vehicle lets go, flies home and lands without
  having placed the sensor.
mission: ../missions/sensor_place.yaml
adapter: sim
world: worlds/wall_never_sticks.yaml
params: {retries: 2}
until: 150 s
expect:
  - {state: checking, count: 3}
  - {state: place, count: 3}
  - {state: post_place, count: 1, within: [{exited: checking, entry: 3}, {exited: checking, entry: 3, plus: 0.05 s}]}
  - {sequence: [checking, pre_place, place, checking, pre_place, place, checking, post_place, going_home]}
  - {state: done, never: true}
  - {final_state: landed_without_sensor}
