# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_place_timeout
description: >
  Placing cannot finish in time (a 2 s place timeout, shorter than a placing takes): each
  timeout goes back to pre_place and tries again; when the retries are used up the vehicle
  gives up, lands, and the run ends unfinished.
mission: ../missions/pick_place.yaml
adapter: sim
params: {place_timeout: 2 s, place_retries: 2}
until: 90 s
expect:
  - {state: place, within: [20 s, 30 s]}
  - {state: touchdown, within: [25 s, 70 s]}
  - {final_state: landed_unfinished}
