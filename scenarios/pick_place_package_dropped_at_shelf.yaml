# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_package_dropped_at_shelf
description: >
  The magnet lets go of the first package in front of the shelf (pre_place): it falls to the
  floor, where the camera cannot find it. The recovery edge of pre_place goes back to the
  table; the other two packages are sorted, and the vehicle lands with the mission unfinished.
mission: ../missions/pick_place.yaml
adapter: sim
until: 200 s
timeline:
  - {at: 19 s, fault: grip_lost}
expect:
  - {state: pre_place, within: [17 s, 18 s]}
  - {state: reset_visual_servoing, within: [19.4 s, 20 s]}
  - {state: place, within: [35 s, 50 s]}
  - {final_state: landed_unfinished}
