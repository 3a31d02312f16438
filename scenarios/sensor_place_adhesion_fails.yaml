# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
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
  - {state: checking, within: [8 s, 20 s]}
  - {state: post_place, within: [20 s, 100 s]}
  - {state: done, never: true}
  - {final_state: landed_without_sensor}
