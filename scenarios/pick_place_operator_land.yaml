# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 1
name: pick_place_operator_land
description: >
  The operator sends 'land' while the vehicle servos to its first package (pre_pick): the
  mission-wide event handler flies it back over the take-off point (giving_up) and lands, and
  the run ends unfinished. Before the handler, only hovering took 'land': here it was dropped
  and the mission went on to place every package.
mission: ../missions/pick_place.yaml
adapter: sim
until: 60 s
timeline:
  - {at: 7 s, event: land}
expect:
  - {state: pre_pick, within: [5 s, 7 s]}
  - {state: giving_up, within: [7 s, 7.05 s]}
  - {state: pick, never: true}
  - {state: touchdown, within: [7 s, 30 s]}
  - {sequence: [pre_pick, giving_up, touchdown, landed_unfinished]}
  - {state: giving_up, count: 1}
  - {signal: var.cut_short, max: 0, within: [0 s, 6.9 s]}
  - {signal: var.cut_short, min: 1, within: [7.1 s, 60 s]}
  - {final_state: landed_unfinished}
  - {final: failure}
