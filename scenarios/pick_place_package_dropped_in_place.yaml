# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_package_dropped_in_place
description: >
  The magnet lets go of the first package while place servos it onto its slot, before the
  release: the package falls. place reports 'dropped' (its switch open for 0.3 s), never
  'placed', and the recovery edge goes back to the table; the other two packages are sorted
  and the run ends unfinished. Before, place released nothing, said 'placed', and the mission
  ended in done with a package on the floor (found by benchmarks/fault_matrix.py).
mission: ../missions/pick_place.yaml
adapter: sim
until: 200 s
timeline:
  - {at: {entered: place, plus: 0.2 s}, fault: grip_lost}
expect:
  - {state: reset_visual_servoing, within: [{entered: place, plus: 0.5 s}, {entered: place, plus: 0.6 s}]}
  - {command: gripper, value: release, never: true, within: [{entered: place}, {entered: place, plus: 0.45 s}]}
  - {signal: var.placed, max: 0, within: [0 s, {entered: place, entry: 2}]}
  - {state: done, never: true}
  - {final_state: landed_unfinished}
  - {final: failure}
